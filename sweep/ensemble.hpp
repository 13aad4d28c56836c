// formation_sweep ensemble: seeded perturbation ensembles of a robot
// scenario (docs/paper_vs_repaired.md, "Claims over ensembles").
#pragma once

namespace formation::sweep {

/// `formation_sweep ensemble SCENARIO ...`: argv[0] is "ensemble". Returns
/// the exit code (2 for a usage or scenario error).
int EnsembleMain(int argc, char** argv);

}  // namespace formation::sweep

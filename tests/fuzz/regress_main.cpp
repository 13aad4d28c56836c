// Corpus regression runner: the main() a fuzz target gets when it is built
// without libFuzzer (the main build's g++). Runs every file given, or every
// file under every directory given, through LLVMFuzzerTestOneInput once, in
// name order. A crash, an abort (fuzz::Finding, a failed assertion) or an
// escaping exception stops it with the name of the input on stderr; exit 0
// means every input ran.
//
//   fuzz_<target>_regress [-v] PATH...
//   fuzz_<target>_regress --expect-finding PATH...
//
// --expect-finding is for the inputs of findings/ (README.md): each input
// runs in a child process, which must fail (abort, crash or non-zero exit)
// with FORMATION_FUZZ_KNOWN_FINDINGS set; an input that runs clean means the
// bug is fixed, and the runner fails asking for the input to be moved into
// the corpus.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) __attribute__((weak));

namespace {

char g_current[4096] = "(none)";

void OnFatalSignal(int sig) {
  const char* prefix = "fuzz regression: fatal signal while running input ";
  (void)!write(2, prefix, std::strlen(prefix));
  (void)!write(2, g_current, std::strlen(g_current));
  (void)!write(2, "\n", 1);
  signal(sig, SIG_DFL);
  raise(sig);
}

}  // namespace

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  bool verbose = false, expect_finding = false;
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-v") {
      verbose = true;
      continue;
    }
    if (arg == "--expect-finding") {
      expect_finding = true;
      continue;
    }
    const std::filesystem::path p(arg);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) inputs.push_back(e.path());
      }
    } else if (std::filesystem::is_regular_file(p)) {
      inputs.push_back(p);
    } else {
      std::fprintf(stderr, "fuzz regression: no such file or directory: %s\n", arg.c_str());
      return 2;
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "usage: %s [-v] FILE_OR_DIR... (no inputs found)\n", argv[0]);
    return 2;
  }
  std::sort(inputs.begin(), inputs.end());
  if (expect_finding) {
    setenv("FORMATION_FUZZ_KNOWN_FINDINGS", "1", 1);
    int fixed = 0;
    for (const auto& path : inputs) {
      std::ifstream in(path, std::ios::binary);
      const std::vector<std::uint8_t> data((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
      std::fflush(nullptr);
      const pid_t child = fork();
      if (child == 0) {
        LLVMFuzzerTestOneInput(data.empty() ? nullptr : data.data(), data.size());
        std::fflush(nullptr);
        _exit(0);
      }
      int status = 0;
      waitpid(child, &status, 0);
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        std::fprintf(stderr,
                     "fuzz regression: %s no longer fails: its bug looks fixed. Move it into "
                     "tests/fuzz/corpus/<target>/ and remove its SkipKnownFinding() guard "
                     "(tests/fuzz/README.md).\n",
                     path.c_str());
        ++fixed;
      } else {
        std::printf("fuzz regression: %s still reproduces its finding (expected)\n", path.c_str());
      }
    }
    return fixed == 0 ? 0 : 1;
  }
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) signal(sig, OnFatalSignal);
  for (const auto& path : inputs) {
    std::snprintf(g_current, sizeof g_current, "%s", path.c_str());
    std::ifstream in(path, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    if (verbose) std::fprintf(stderr, "%s (%zu bytes)\n", path.c_str(), bytes.size());
    // A copy of exactly the input's size, as libFuzzer passes it (an
    // overread past the end is then at least a heap overflow).
    std::vector<std::uint8_t> data(bytes.begin(), bytes.end());
    LLVMFuzzerTestOneInput(data.empty() ? nullptr : data.data(), data.size());
  }
  std::printf("fuzz regression: %zu inputs ran\n", inputs.size());
  return 0;
}

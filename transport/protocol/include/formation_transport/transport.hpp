// Umbrella header of formation_transport.
#pragma once

#include "formation_dds/config.hpp"         // IWYU pragma: export
#include "formation_dds/duration.hpp"       // IWYU pragma: export
#include "formation_dds/entity.hpp"         // IWYU pragma: export
#include "formation_dds/error.hpp"          // IWYU pragma: export
#include "formation_dds/listener.hpp"       // IWYU pragma: export
#include "formation_dds/participant.hpp"    // IWYU pragma: export
#include "formation_dds/reader.hpp"         // IWYU pragma: export
#include "formation_dds/topic.hpp"          // IWYU pragma: export
#include "formation_dds/waitset.hpp"        // IWYU pragma: export
#include "formation_dds/writer.hpp"         // IWYU pragma: export
#include "formation_transport/barrier.hpp"  // IWYU pragma: export
#include "formation_transport/hostile.hpp"  // IWYU pragma: export
#include "formation_transport/qos.hpp"      // IWYU pragma: export
#include "formation_transport/topics.hpp"   // IWYU pragma: export

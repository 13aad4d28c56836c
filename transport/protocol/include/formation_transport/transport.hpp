// Umbrella header of formation_transport.
#pragma once

#include "formation_transport/barrier.hpp"      // IWYU pragma: export
#include "formation_transport/config.hpp"       // IWYU pragma: export
#include "formation_transport/duration.hpp"     // IWYU pragma: export
#include "formation_transport/entity.hpp"       // IWYU pragma: export
#include "formation_transport/error.hpp"        // IWYU pragma: export
#include "formation_transport/hostile.hpp"      // IWYU pragma: export
#include "formation_transport/listener.hpp"     // IWYU pragma: export
#include "formation_transport/participant.hpp"  // IWYU pragma: export
#include "formation_transport/qos.hpp"          // IWYU pragma: export
#include "formation_transport/reader.hpp"       // IWYU pragma: export
#include "formation_transport/topic.hpp"        // IWYU pragma: export
#include "formation_transport/topics.hpp"       // IWYU pragma: export
#include "formation_transport/waitset.hpp"      // IWYU pragma: export
#include "formation_transport/writer.hpp"       // IWYU pragma: export

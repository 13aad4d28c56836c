// JSON Schemas (draft 2020-12) of the project topics' JSON encoding, exactly
// as codec.hpp's ToJson writes a sample: an object with every IDL field
// required, doubles as numbers or null (non-finite values), integers with
// the range of their IDL type, bounded strings and sequences with their
// bound. Derived from the codec's own field lists (codec_fields.hpp) and the
// C types of the generated structs, so schema and encoding cannot drift
// apart. Used as the MCAP schemas (encoding "jsonschema") and by the viewer.
#pragma once

#include <string_view>

#include "common.hpp"

namespace formation::spy {

/// The schema of one project topic ("formation/world_tick", ...). Throws
/// SpyError(kUsage) naming the known topics for any other name.
Json TopicJsonSchema(std::string_view topic);

}  // namespace formation::spy

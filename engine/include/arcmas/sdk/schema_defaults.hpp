// Deprecated: this header moved to <arcmas/schema_defaults.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/schema_defaults.hpp"

// Deprecated: this header moved to <arcmas/toolkit/json_text.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/json_text.hpp"

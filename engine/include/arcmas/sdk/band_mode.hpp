// Deprecated: this header moved to <arcmas/toolkit/band_mode.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/band_mode.hpp"

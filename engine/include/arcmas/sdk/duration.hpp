// Deprecated: this header moved to <arcmas/duration.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/duration.hpp"

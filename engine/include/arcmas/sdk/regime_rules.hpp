// Deprecated: this header moved to <arcmas/toolkit/regime_rules.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/regime_rules.hpp"

// Deprecated: this header moved to <arcmas/plugin.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/plugin.hpp"

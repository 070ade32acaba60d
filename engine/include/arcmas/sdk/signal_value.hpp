// Deprecated: this header moved to <arcmas/toolkit/signal_value.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/signal_value.hpp"

// Deprecated: this header moved to <arcmas/context.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/context.hpp"

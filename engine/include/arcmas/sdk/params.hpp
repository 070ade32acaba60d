// Deprecated: this header moved to <arcmas/params.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/params.hpp"

// Deprecated: this header moved to <arcmas/toolkit/cassette_format.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/cassette_format.hpp"

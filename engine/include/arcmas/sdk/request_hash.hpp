// Deprecated: this header moved to <arcmas/toolkit/request_hash.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/request_hash.hpp"

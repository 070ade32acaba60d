// Deprecated: this header moved to <arcmas/toolkit/llm_failure.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/llm_failure.hpp"

// Deprecated: this header moved to <arcmas/toolkit/prompt_template.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/prompt_template.hpp"

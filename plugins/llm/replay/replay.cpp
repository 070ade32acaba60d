#include "replay.hpp"

#include "replay_schema.hpp"

namespace arcmas::plugins {

ReplayBackend::ReplayBackend(const sdk::Params& params, const sdk::Context&, sdk::Host&)
    : cassette_(params.string("cassette")) {}

sdk::LlmBackend::Reply ReplayBackend::complete(const std::string&) {
  Reply r;
  r.fatal = true;
  r.error = "replay: the host answers this backend from its cassette " + cassette_ +
            " (the parameter marked x-arcmas-cassette); this host asked the plugin instead";
  return r;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::ReplayBackend, "replay", "0.2.0", replay_param_schema)

// arcmas serve DIR [--port P] [--host H --allow-remote]: a read-only web
// view of the runs and campaigns under DIR while they run. It lists them
// with status, progress, ETA and metrics so far, and draws a run's
// figures as far as the run has flushed them, with the report's chart
// script and the charting library inlined in the page. It never writes
// into DIR, refuses any path outside it, and stops on SIGINT or SIGTERM.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "codec/output_file.hpp"
#include "report/figure_data.hpp"
#include "report/interactive_figures.hpp"
#include "report/run_index.hpp"
#include "run/stop_signals.hpp"
#include "serve_pages.hpp"

namespace arcmas::cli {

namespace {

namespace fs = std::filesystem;

// At most this much trajectory text per answer; the page asks again for the rest.
constexpr std::size_t kChunkBytes = 4u << 20;

// Nothing on a page may reach beyond this server.
constexpr const char* kPolicy =
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; connect-src 'self'; "
    "img-src 'self' data:; base-uri 'none'; form-action 'none'";

struct ServeOptions {
  std::string dir;
  std::string host{"127.0.0.1"};
  int port{8765};
  bool allow_remote{false};
};

bool loopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host == "::1"; }

void page(httplib::Response& res, const std::string& html) {
  res.set_header("Content-Security-Policy", kPolicy);
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_content(html, "text/html; charset=utf-8");
}

void refuse(httplib::Response& res, int status, const std::string& why) {
  res.status = status;
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_content(why + "\n", "text/plain; charset=utf-8");
}

std::string html_text(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

// The run page: the live script with the report's chart script and uPlot
// when it is installed; else the simple drawing and a note that says why.
std::string run_page() {
  std::string why;
  const auto lib = find_chart_library(why);
  std::string h = kServeRunHead;
  if (lib) h += fmt::format("<style>\n{}\n</style>\n<style>\n{}\n</style>\n", lib->css, report_charts_css());
  std::string body = kServeRunBody;
  const std::string marker = "<!--figures-note-->";
  body.replace(body.find(marker), marker.size(),
               lib ? std::string()
                   : fmt::format("<p class=\"notice\" id=\"static-figures-note\">Simple drawing: {}.</p>", html_text(why)));
  h += body;
  if (lib) h += fmt::format("<script>\n{}\n</script>\n<script>\n{}\n</script>\n", lib->js, report_charts_js());
  h += fmt::format("<script>{}</script></body></html>\n", kServeRunScript);
  return h;
}

// The run outputs a page may read, named as in the run directory.
bool readable_output(const std::string& name) {
  if (name == "trajectory.csv" || name == "supervisor.jsonl") return true;
  const std::string dir = "agents/", ext = ".jsonl";
  if (name.size() <= dir.size() + ext.size() || name.compare(0, dir.size(), dir) != 0 ||
      name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
    return false;
  const std::string agent = name.substr(dir.size(), name.size() - dir.size() - ext.size());
  return agent.find('/') == std::string::npos && agent.find("..") == std::string::npos && agent.find('\\') == std::string::npos;
}

ExitCode serve(const ServeOptions& o) {
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(o.dir, ec);
  if (ec || !fs::is_directory(root, ec)) {
    fmt::print(stderr, "error: {}: not a directory\n", o.dir);
    return kBadInput;
  }
  if (!loopback(o.host) && !o.allow_remote) {
    fmt::print(stderr,
               "error: --host {}: not a loopback address; the runs' data would be open to the network. Add "
               "--allow-remote to serve it there anyway\n",
               o.host);
    return kBadInput;
  }
  if (o.port < 0 || o.port > 65535) {
    fmt::print(stderr, "error: --port {}: not a port (0 to 65535; 0 picks a free one)\n", o.port);
    return kBadInput;
  }

  httplib::Server server;
  server.Get("/", [](const httplib::Request&, httplib::Response& res) { page(res, kServeIndexPage); });
  const std::string run_html = run_page();
  server.Get("/run", [&](const httplib::Request&, httplib::Response& res) { page(res, run_html); });
  // The browser asks for an icon of its own accord: nothing, rather than a 404 in its console.
  server.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  server.Get("/api/runs", [&](const httplib::Request&, httplib::Response& res) {
    nlohmann::json index = index_runs(root);
    index["root"] = root.string();
    res.set_content(index.dump(), "application/json");
  });
  // The run directory a request names, or the refusal already answered.
  auto run_dir = [&](const httplib::Request& req, httplib::Response& res) -> std::optional<fs::path> {
    const std::string rel = req.get_param_value("run");
    const auto dir = path_under(root, rel);
    if (!dir) {
      refuse(res, 403, fmt::format("refused: '{}' is not a path inside the served folder", rel));
      return std::nullopt;
    }
    if (!fs::is_regular_file(*dir / "manifest.json")) {
      refuse(res, 404, fmt::format("'{}' is not a run directory", rel));
      return std::nullopt;
    }
    return dir;
  };
  // Whole lines of one output from a byte offset, as far as it is flushed.
  auto chunk_of = [&](const std::string& name, const httplib::Request& req, httplib::Response& res) {
    const auto dir = run_dir(req, res);
    if (!dir) return;
    // The file itself resolved inside the folder too (a link in a run directory is not followed out).
    if (!path_under(root, req.get_param_value("run") + "/" + name))
      return refuse(res, 403, fmt::format("refused: '{}' leads outside the served folder", name));
    std::uint64_t offset = 0;
    try {
      offset = req.has_param("offset") ? std::stoull(req.get_param_value("offset")) : 0;
    } catch (const std::exception&) {
      return refuse(res, 400, "offset: not a number");
    }
    const TrajectoryChunk chunk = read_output_chunk(*dir, name, offset, kChunkBytes);
    const bool exists = !find_output(*dir, name).empty();
    // Spelled with its charset, which httplib does not take for a type to
    // compress: brotli takes tens of seconds over a chunk of megabytes, and
    // on loopback the bytes cost nothing.
    res.set_content(nlohmann::json{{"text", chunk.text}, {"next", chunk.next}, {"at_end", chunk.at_end},
                                   {"exists", exists}}
                        .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                    "application/json; charset=utf-8");
  };
  server.Get("/api/trajectory",
             [&](const httplib::Request& req, httplib::Response& res) { chunk_of("trajectory.csv", req, res); });
  server.Get("/api/file", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.get_param_value("file");
    if (!readable_output(name))
      return refuse(res, 403,
                    fmt::format("refused: '{}' is not trajectory.csv, supervisor.jsonl or agents/<name>.jsonl", name));
    chunk_of(name, req, res);
  });
  // What the run page draws and how: figure_data()'s choice for this run.
  server.Get("/api/figure_layout", [&](const httplib::Request& req, httplib::Response& res) {
    const auto dir = run_dir(req, res);
    if (!dir) return;
    try {
      res.set_content(figure_layout(*dir).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                      "application/json");
    } catch (const std::exception& e) {
      // Not yet (no header flushed) or a manifest that cannot be read: the page asks again.
      refuse(res, 409, e.what());
    }
  });
  // Read-only: nothing but GET is answered (httplib answers the rest 404).

  int port = o.port;
  if (port == 0) {
    port = server.bind_to_any_port(o.host);
    if (port < 0) {
      fmt::print(stderr, "error: cannot listen on {}\n", o.host);
      return kRunFailed;
    }
  } else if (!server.bind_to_port(o.host, port)) {
    fmt::print(stderr, "error: cannot listen on {}:{} (in use?); --port 0 picks a free port\n", o.host, port);
    return kRunFailed;
  }
  if (!loopback(o.host))
    fmt::print(stderr, "warning: serving {} to the network on {}:{}; anyone who reaches it can read these runs\n",
               root.string(), o.host, port);
  fmt::print("serving {} on http://{}:{}/ (read-only; Ctrl-C stops)\n", root.string(),
             o.host.find(':') != std::string::npos ? "[" + o.host + "]" : o.host, port);
  std::fflush(stdout);

  StopSignals signals;
  std::thread listener([&] { server.listen_after_bind(); });
  while (!signals.stopped()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server.stop();
  listener.join();
  fmt::print("stopped\n");
  return kComplete;
}

}  // namespace

Command add_serve_command(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  auto* cmd = app.add_subcommand("serve", "Serve a live, read-only view of the runs and campaigns in a folder");
  cmd->description(
      "Serve a read-only web view of the runs and campaigns under DIR: a page listing them with status, progress, "
      "ETA and metrics so far, and per run its figures (those arcmas plot draws, interactive as in a compare's "
      "report.html) as far as the run has flushed its files, growing while it runs. Nothing is written into DIR; "
      "paths outside it are refused. Listens on 127.0.0.1 unless --host "
      "and --allow-remote say otherwise; SIGINT or SIGTERM stops it.");
  cmd->add_option("dir", o->dir, "The folder of run directories and campaigns to show")->required();
  cmd->add_option("--port,-p", o->port, "TCP port (default 8765; 0 picks a free one, printed on start)");
  cmd->add_option("--host", o->host, "Address to listen on (default 127.0.0.1)");
  cmd->add_flag("--allow-remote", o->allow_remote,
                "Allow a --host that is not a loopback address (the runs' data become readable from the network)");
  return Command{cmd, [o] { return serve(*o); }};
}

const CommandRegistration kServeCommand{65, add_serve_command};

}  // namespace arcmas::cli

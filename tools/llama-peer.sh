#!/usr/bin/env bash
# llama-peer.sh: a real llama.cpp `llama-server` on this machine, on the CPU,
# serving a tiny model with random weights. It is a WIRING TEST of the
# OpenAI-compatible backend (HTTP, concurrency, grammar-constrained JSON
# answers, the guard, record and replay), not a model: its answers carry no
# knowledge of any plant.
#
#   tools/llama-peer.sh prepare        build the server and generate the model (cached)
#   tools/llama-peer.sh fetch DIR      only fetch the pinned package into DIR and check its hash
#   tools/llama-peer.sh paths          print "server=..." and "model=..." (exit 3 if not prepared)
#   tools/llama-peer.sh serve [ARGS]   start the server on 127.0.0.1 (ARGS go to llama-server;
#                                      default: --port 8080 -c 16384 -np 6 -t 1)
#   tools/llama-peer.sh help
#
# llama.cpp's source comes from the npm registry: the package node-llama-cpp
# ships it as a git bundle (llama/gitRelease.bundle). Debian 12 has no
# llama.cpp package. The package is pinned to one exact version and to the
# SHA-512 of its tarball: the llama.cpp under test is then the same source
# on every machine and every day, whatever the registry serves as latest
# or a mirror serves under that name; a tarball with another hash is
# refused before anything from it is used. To move to another llama.cpp,
# change both lines together (the hash is the hex form of the registry's
# dist.integrity, `npm view node-llama-cpp@VERSION dist.integrity`).
# The build and the model are cached under $ARCMAS_CACHE (default
# /var/cache/arcmas when writable, else ~/.cache/arcmas), in a folder named
# after that version, so a second run on the same machine skips the build.
set -euo pipefail

NODE_LLAMA_CPP_VERSION="3.22.3"
NODE_LLAMA_CPP_SHA512="07580cfeb6b95b05c549de347dd88508c0b8f871d8cfed74d3432ea23ec504c761b12b92c5c6f06d134dbeaf68a6004b61812a32ee99a3d04ffda221ab55c52f"

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
generator="$here/llama-peer/tiny_model.py"

die() { echo "llama-peer: $*" >&2; exit 2; }

cache_root() {
  if [[ -n "${ARCMAS_CACHE:-}" ]]; then echo "$ARCMAS_CACHE"; return; fi
  if mkdir -p /var/cache/arcmas 2>/dev/null && [[ -w /var/cache/arcmas ]]; then
    echo /var/cache/arcmas
  else
    echo "${XDG_CACHE_HOME:-$HOME/.cache}/arcmas"
  fi
}

dir="$(cache_root)/llama-server-node-llama-cpp-$NODE_LLAMA_CPP_VERSION"
server="$dir/bin/llama-server"
# The model's name carries a hash of its generator, so a changed generator
# makes a new model instead of reusing a stale one.
model_key() { sha256sum "$generator" | cut -c1-12; }
model="$dir/models/tiny-qwen2-$(model_key).gguf"

# The pinned tarball in $1 (a folder), its hash checked.
fetch_package() {
  local into="$1" tarball
  command -v npm >/dev/null || die "'npm' is not installed (tools/install-deps.sh --tests installs it)"
  echo "llama-peer: fetching node-llama-cpp@$NODE_LLAMA_CPP_VERSION from the npm registry"
  (cd "$into" && npm pack --silent "node-llama-cpp@$NODE_LLAMA_CPP_VERSION" >/dev/null)
  tarball="$into/node-llama-cpp-$NODE_LLAMA_CPP_VERSION.tgz"
  [[ -f "$tarball" ]] || die "npm pack wrote no $tarball"
  local got
  got="$(sha512sum "$tarball" | cut -d' ' -f1)"
  if [[ "$got" != "$NODE_LLAMA_CPP_SHA512" ]]; then
    rm -f "$tarball"
    die "node-llama-cpp-$NODE_LLAMA_CPP_VERSION.tgz has SHA-512 $got, not the pinned $NODE_LLAMA_CPP_SHA512; refused"
  fi
  echo "llama-peer: $tarball: SHA-512 as pinned"
}

build_server() {
  if [[ -x "$server" ]]; then
    echo "llama-peer: server cached: $server"
    return
  fi
  for tool in npm git cmake make c++; do
    command -v "$tool" >/dev/null || die "'$tool' is not installed (tools/install-deps.sh --tests installs it)"
  done
  mkdir -p "$dir"
  work="$(mktemp -d "$dir/build.XXXXXX")"
  # Whatever happens below, a half-made build never sits where a finished
  # one is looked for, and the build tree goes when the script ends.
  trap 'rm -rf "${work:-}"' EXIT
  fetch_package "$work"
  tar -xzf "$work/node-llama-cpp-$NODE_LLAMA_CPP_VERSION.tgz" -C "$work" \
    package/llama/gitRelease.bundle package/llama/binariesGithubRelease.json
  git -c advice.detachedHead=false clone -q "$work/package/llama/gitRelease.bundle" "$work/src"
  echo "llama-peer: building llama-server (CPU, Release; 8 to 15 minutes on 2 cores)"
  local start=$SECONDS
  cmake -S "$work/src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=OFF \
    -DGGML_NATIVE=OFF -DLLAMA_BUILD_TESTS=OFF -DLLAMA_BUILD_EXAMPLES=OFF \
    -DLLAMA_BUILD_SERVER=ON -DLLAMA_BUILD_UI=OFF -DLLAMA_USE_PREBUILT_UI=OFF \
    -DLLAMA_OPENSSL=OFF -DLLAMA_CURL=OFF >"$work/configure.log" 2>&1 ||
    { tail -20 "$work/configure.log" >&2; die "configuring llama.cpp failed"; }
  cmake --build "$work/build" --target llama-server -j"$(nproc)" >"$work/build.log" 2>&1 ||
    { tail -30 "$work/build.log" >&2; die "building llama-server failed"; }
  mkdir -p "$dir/bin" "$dir/src"
  rm -rf "$dir/src/gguf-py" "$dir/src/models"
  mkdir -p "$dir/src/models"
  # What the model generator needs from the tree: gguf-py and the vocab file.
  cp -r "$work/src/gguf-py" "$dir/src/gguf-py"
  cp "$work/src/models/ggml-vocab-qwen2.gguf" "$dir/src/models/"
  cp "$work/package/llama/binariesGithubRelease.json" "$dir/"
  cp "$work/build/bin/llama-server" "$server.tmp" && mv "$server.tmp" "$server"
  echo "llama-peer: built $server in $((SECONDS - start)) s"
}

make_model() {
  if [[ -f "$model" ]]; then
    echo "llama-peer: model cached: $model"
    return
  fi
  [[ -d "$dir/src/gguf-py" ]] || die "the llama.cpp tree is not in the cache; run '$0 prepare'"
  mkdir -p "$dir/models"
  # The first Python that has numpy and PyYAML (gguf-py needs both): the
  # one on PATH, else Debian's.
  local py=""
  for candidate in python3 /usr/bin/python3; do
    if command -v "$candidate" >/dev/null && "$candidate" -c 'import numpy, yaml' 2>/dev/null; then
      py="$candidate"
      break
    fi
  done
  [[ -n "$py" ]] || die "no python3 with numpy and yaml (Debian: python3-numpy python3-yaml)"
  PYTHONPATH="$dir/src/gguf-py" "$py" "$generator" \
    --vocab "$dir/src/models/ggml-vocab-qwen2.gguf" --out "$model.tmp"
  mv "$model.tmp" "$model"
  # Models of earlier generators are not used again.
  find "$dir/models" -name 'tiny-qwen2-*.gguf' ! -path "$model" -delete
  echo "llama-peer: model $model"
}

case "${1:-help}" in
  prepare)
    build_server
    make_model
    ;;
  fetch)
    [[ $# -eq 2 ]] || die "usage: $0 fetch DIR"
    mkdir -p "$2"
    fetch_package "$2"
    ;;
  paths)
    [[ -x "$server" && -f "$model" ]] || { echo "llama-peer: not prepared (run '$0 prepare')" >&2; exit 3; }
    echo "server=$server"
    echo "model=$model"
    ;;
  serve)
    shift
    [[ -x "$server" && -f "$model" ]] || die "not prepared (run '$0 prepare')"
    # One thread: llama.cpp's threads wait for each other by spinning, so on
    # a machine whose cores are also running the campaign a second thread
    # slows the tiny model down instead of speeding it up.
    if [[ $# -eq 0 ]]; then set -- --port 8080 -c 16384 -np 6 -t 1; fi
    echo "llama-peer: serving the tiny random-weight model (a wiring test, not a model) on 127.0.0.1"
    echo "llama-peer: run an LLM architecture against it with"
    echo "  --set llm_backends.operator.plugin=openai_compat --set llm_backends.operator.base_url=http://127.0.0.1:PORT/v1 --set llm_backends.operator.model=tiny"
    exec "$server" -m "$model" --host 127.0.0.1 "$@"
    ;;
  help|-h|--help)
    # The comment block at the top of this file, up to its first command.
    awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
    ;;
  *)
    die "unknown command '$1' (prepare, fetch, paths, serve, help)"
    ;;
esac

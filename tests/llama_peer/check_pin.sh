#!/usr/bin/env bash
# tools/llama-peer.sh without the network or a build: the script parses,
# its help lists its commands, and a package whose tarball does not have
# the pinned SHA-512 (here written by a stand-in npm) is refused, exit 2,
# and removed. Usage: check_pin.sh SOURCE_DIR
set -euo pipefail
script="$1/tools/llama-peer.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

bash -n "$script" || fail "bash -n $script"
help="$(bash "$script" help)"
for word in prepare fetch paths serve; do
  grep -q "tools/llama-peer.sh $word" <<<"$help" || fail "help does not list '$word'"
done
version="$(sed -n 's/^NODE_LLAMA_CPP_VERSION="\(.*\)"$/\1/p' "$script")"
hash="$(sed -n 's/^NODE_LLAMA_CPP_SHA512="\([0-9a-f]*\)"$/\1/p' "$script")"
[[ "$version" =~ ^[0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "the version pin is not one exact version: '$version'"
[[ ${#hash} -eq 128 ]] || fail "the SHA-512 pin is not 128 hex digits: '$hash'"

# A stand-in npm: `npm pack --silent node-llama-cpp@V` writes a tarball that
# is not the registry's.
mkdir -p "$work/bin" "$work/into"
cat >"$work/bin/npm" <<STUB
#!/bin/sh
[ "\$1" = pack ] || exit 9
[ "\$3" = "node-llama-cpp@$version" ] || { echo "asked for \$3" >&2; exit 9; }
echo "not the package" > "node-llama-cpp-$version.tgz"
STUB
chmod +x "$work/bin/npm"
set +e
out="$(PATH="$work/bin:$PATH" bash "$script" fetch "$work/into" 2>&1)"
rc=$?
set -e
[[ $rc -eq 2 ]] || fail "a tarball with another hash: exit $rc, expected 2 ($out)"
grep -q "not the pinned $hash; refused" <<<"$out" || fail "no refusal naming the pinned hash: $out"
[[ ! -e "$work/into/node-llama-cpp-$version.tgz" ]] || fail "the refused tarball was left"
echo "ok: llama-peer.sh pins node-llama-cpp $version and refuses a tarball of another hash"

#!/usr/bin/env bash
# Vendors three.js for the viewer page: fetches the pinned release from the npm registry,
# checks the tarball against the integrity hash the registry published for it (pinned below),
# and bundles three.module.js with examples/jsm/controls/OrbitControls.js into one minified
# classic script (entry.js beside the output), so that viewer.html works from file://.
#
#   scripts/vendor-three.sh           write assets/vendor/three/{three.bundle.min.js,LICENSE}
#   scripts/vendor-three.sh --check   rebuild in a temporary directory and fail unless the
#                                     committed files are byte-identical
#
# Needs npm, and esbuild from crates/rvdock-plot/browser (`npm ci` there; pinned by its
# package-lock.json). See assets/vendor/three/README.md.
set -euo pipefail

THREE_VERSION=0.187.0
# `npm view three@0.187.0 dist.integrity`
THREE_INTEGRITY=sha512-Qiu7R+Cmh8CstZsY1uJOSWnVlfo7ZtNLV7mF8Jltk3LB3AtDu9cRZlcnRKkAk8Y4z6KKw35z7Y7Urd7jWY8etA==

here="$(cd "$(dirname "$0")/.." && pwd)"
vendor="$here/assets/vendor/three"
esbuild="$here/browser/node_modules/.bin/esbuild"
check=false
case "${1:-}" in
  --check) check=true ;;
  "") ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac
if [ ! -x "$esbuild" ]; then
  echo "vendor-three: $esbuild not found: run 'npm ci' in $here/browser first" >&2
  exit 1
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

(cd "$work" && npm pack --silent "three@$THREE_VERSION" >/dev/null)
tarball="$work/three-$THREE_VERSION.tgz"
got="sha512-$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
if [ "$got" != "$THREE_INTEGRITY" ]; then
  echo "vendor-three: three-$THREE_VERSION.tgz has integrity $got, expected $THREE_INTEGRITY" >&2
  exit 1
fi

mkdir -p "$work/node_modules/three" "$work/out"
tar -xzf "$tarball" -C "$work/node_modules/three" --strip-components=1
cp "$vendor/entry.js" "$work/entry.js"
"$esbuild" "$work/entry.js" --bundle --minify --format=iife --target=es2020 \
  --legal-comments=eof --charset=utf8 --log-level=warning \
  --outfile="$work/out/three.bundle.min.js"
cp "$work/node_modules/three/LICENSE" "$work/out/LICENSE"

if $check; then
  status=0
  for f in three.bundle.min.js LICENSE; do
    if ! cmp -s "$work/out/$f" "$vendor/$f"; then
      echo "vendor-three: $vendor/$f differs from three@$THREE_VERSION as bundled here" >&2
      status=1
    fi
  done
  [ $status -eq 0 ] && echo "vendor-three: assets/vendor/three matches three@$THREE_VERSION ($THREE_INTEGRITY)"
  exit $status
fi
cp "$work/out/three.bundle.min.js" "$work/out/LICENSE" "$vendor/"
echo "vendor-three: wrote $vendor/three.bundle.min.js ($(wc -c <"$vendor/three.bundle.min.js") bytes) from three@$THREE_VERSION"
echo "sha256 $(sha256sum "$vendor/three.bundle.min.js" | cut -d' ' -f1)"

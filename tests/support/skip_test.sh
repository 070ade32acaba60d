#!/bin/sh
# A test that cannot run here: says why and exits 77, which CTest reports as
# "Skipped" (SKIP_RETURN_CODE, cmake/ArcmasTests.cmake). Under CI every tool
# is installed, so there the same test fails.
echo "skipped: $1"
if [ -n "${CI+set}" ]; then
  echo "CI is set: a test that cannot run fails"
  exit 1
fi
exit 77

#!/bin/sh
# The optional extra step: the contract checks that come with the project's
# data source (a folder `shared/` beside the checkout, which may hold newer
# checks and more data than datasets/) run against that folder's datasets.
# Nothing requires it: without the folder this prints why and exits 77, which
# ctest reports as skipped.
#   shared_checks.sh TCPCAL_CLI SHARED_DIR
set -u
cli=$1
shared=$2
if [ ! -d "$shared/tools" ] || [ ! -d "$shared/datasets" ]; then
  echo "skipped: no $shared/tools and $shared/datasets beside the checkout"
  exit 77
fi
status=0
/usr/bin/python3 "$shared/tools/check_datasets.py" "$cli" -- "$shared/datasets" || status=1
/usr/bin/python3 "$shared/tools/check_datasets.py" "$cli" -- "$shared/datasets/joints" || status=1
/usr/bin/python3 "$shared/tools/check_bad_inputs.py" "$cli" -- "$shared/datasets/bad" || status=1
if [ -d "$shared/datasets/frame" ]; then
  # The shared folder's own check_frame.py if it has one, else ours.
  check_frame="$shared/tools/check_frame.py"
  [ -f "$check_frame" ] || check_frame="$(dirname "$0")/check_frame.py"
  /usr/bin/python3 "$check_frame" "$cli" -- "$shared/datasets/frame" || status=1
fi
exit $status

#!/bin/sh
# Review of the study files a pull request changes (docs/review.md, "In CI"): each changed
# study file is checked for the canonical layout, and its engineering difference against the
# base revision is appended, as markdown, to the job summary.
#
#   BASE      the revision to compare with (default origin/main)
#   FREQSTUDY the freqstudy binary (default: freqstudy on the PATH)
#   GITHUB_STEP_SUMMARY  where the markdown goes (default: standard output)
#
# Exit status: 0 when no study moved, 1 when one did (or is not in the layout), 2 on an error.
set -u
BASE=${BASE:-origin/main}
FREQSTUDY=${FREQSTUDY:-freqstudy}
SUMMARY=${GITHUB_STEP_SUMMARY:-/dev/stdout}
status=0
changed=$(git diff --name-only --diff-filter=AM "$BASE"...HEAD -- '*.study') || exit 2
if [ -z "$changed" ]; then
    echo "No study file changed against $BASE." >> "$SUMMARY"
    exit 0
fi
for file in $changed; do
    if ! "$FREQSTUDY" fmt --check "$file" > /dev/null; then
        echo "\`$file\` is not in the canonical layout: run \`freqstudy fmt $file\`." >> "$SUMMARY"
        status=1
    fi
    if git cat-file -e "$BASE:$file" 2> /dev/null; then
        "$FREQSTUDY" diff --markdown "$BASE:$file" "HEAD:$file" >> "$SUMMARY"
        code=$?
    else
        echo "\`$file\` is new in this change." >> "$SUMMARY"
        code=0
    fi
    if [ "$code" -eq 2 ]; then exit 2; fi
    if [ "$code" -eq 1 ]; then status=1; fi
done
exit $status

#!/usr/bin/env bash
# Land a background study's store on this checkout's branch by copying, not merging:
#   benchmarks/land_store.sh WORKTREE STORE      e.g. ../study results/reference/budget-8x
# Copies every finished trial (a folder with DONE) of WORKTREE/STORE that this checkout's STORE
# lacks or holds unfinished, the store's own files (suite.json, references.json, any other file at
# its top), then the mid-trial checkpoints as the worktree has them (none once every trial has
# finished), and commits them here in one commit. A trial folder this checkout
# already holds finished is left as it is: it may carry evaluations made since
# (`robench evaluate` writes beside a trial, never over its own files).
# Why not `git merge`: it would put the branch's commits here, its rolling checkpoint commit
# among them, which the run can then no longer replace (another branch holds it), so each later
# round would stack another version of the checkpoints in the history; copying lands the
# store's state alone, and the study's branch is deleted once its run has ended.
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 WORKTREE STORE" >&2; exit 2; }
cd "$(dirname "$0")/.."
FROM=$1/$2
STORE=$2
[ -d "$FROM" ] || { echo "no store at $FROM: is $1 the study's worktree?" >&2; exit 2; }
mkdir -p "$STORE"
added=0
for done in "$FROM"/*/DONE; do
  [ -e "$done" ] || continue
  trial=$(basename "$(dirname "$done")")
  [ -e "$STORE/$trial/DONE" ] && continue
  rm -rf "${STORE:?}/$trial"
  cp -a "$FROM/$trial" "$STORE/$trial"
  added=$((added + 1))
done
# the store's own files (its plan, references, an Optuna database) as the worktree has them
find "$FROM" -maxdepth 1 -type f -exec cp -a {} "$STORE/" \;
rm -rf "${STORE:?}/.checkpoints"
[ -d "$FROM/.checkpoints" ] && cp -a "$FROM/.checkpoints" "$STORE/.checkpoints"
git add -A -- "$STORE"
if git diff --cached --quiet -- "$STORE"; then
  echo "nothing to land: $STORE holds every finished trial of $FROM"
  exit 0
fi
total=$(find "$STORE" -name DONE | wc -l)
[ "$added" -eq 1 ] && s= || s=s
git commit -q -m "$(basename "$STORE"): $added finished trial$s landed from the study's worktree ($total done)" -- "$STORE"
echo "landed $added trial$s ($total done) in $STORE"

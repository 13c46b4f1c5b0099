# Sourced by the resume scripts (run from the repository root):
#   worktree TREE BRANCH START
# makes the git worktree TREE on BRANCH, the branch made at START when it does not exist
# yet; a TREE that exists already is left as it is.
worktree() {
  local tree=$1 branch=$2 start=$3
  [ -d "$tree" ] && return 0
  if git show-ref --verify --quiet "refs/heads/$branch"; then
    git worktree add "$tree" "$branch"
  else
    git worktree add -b "$branch" "$tree" "$start"
  fi
}

# Sourced by the install scripts: sets the array as_root to () when root, to (sudo) when sudo is
# there, and returns 1 otherwise (the caller says what it then does).
find_as_root() {
  if [ "$(id -u)" -eq 0 ]; then
    as_root=()
  elif command -v sudo >/dev/null 2>&1; then
    as_root=(sudo)
  else
    return 1
  fi
}

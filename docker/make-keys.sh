#!/bin/sh
# pong-make-keys DIR ROLE...: the CURVE keys of a deployment, made once in DIR (a volume):
#   DIR/server.key, DIR/server.pub          the server's pair (--curve-secret-key, and every
#                                           client's --server-public-key)
#   DIR/clients/ROLE.key, DIR/clients/ROLE.pub   one pair per client role (--client-secret-key)
# DIR/clients is the server's --authorized-keys: it reads the *.pub files there and nothing
# else. A pair that exists is kept, so a rerun changes nothing; a new role gets a new pair.
# DIR, DIR/clients and every file in them are readable by the user running this alone (0700,
# 0600).
set -eu
[ $# -ge 2 ] || { echo "usage: pong-make-keys DIR ROLE..." >&2; exit 2; }
dir="$1"
shift
for role in "$@"; do
  case "$role" in
    [!A-Za-z0-9]* | *[!A-Za-z0-9_-]* | "")
      echo "pong-make-keys: role '$role' is not a name (letters, digits, - and _)" >&2
      exit 2
      ;;
  esac
done
umask 077
mkdir -p "$dir/clients"
chmod 0700 "$dir" "$dir/clients"

# make_pair PREFIX: the pair PREFIX.key and PREFIX.pub unless both exist. The pair is written
# in a scratch folder of DIR and moved in, the .pub last, so that an interrupted run leaves no
# half pair that counts as made.
make_pair() {
  if [ -f "$1.pub" ] && [ -f "$1.key" ]; then
    echo "kept $1.key and $1.pub"
    return
  fi
  scratch="$(mktemp -d "$dir/.new.XXXXXX")"
  pong-keygen "$scratch/pair" >/dev/null
  mv "$scratch/pair.key" "$1.key"
  mv "$scratch/pair.pub" "$1.pub"
  rmdir "$scratch"
  echo "made $1.key and $1.pub: $(cat "$1.pub")"
}

make_pair "$dir/server"
for role in "$@"; do
  make_pair "$dir/clients/$role"
done

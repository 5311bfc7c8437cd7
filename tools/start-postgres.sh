#!/usr/bin/env bash
# Starts a throw-away PostgreSQL server for dcf's memory tests, on loopback only, and writes
# the URL of a database the tests may use. PostgreSQL refuses to run as root, so as root the
# cluster belongs to the postgres user; as any other user it belongs to that user.
#
#   tools/start-postgres.sh            # start (idempotent) and print the URL
#   . "${DCF_PG_DIR:-/tmp/dcf-postgres}/url.env"   # export DCF_TEST_POSTGRES_URL
#   tools/start-postgres.sh stop       # stop the server (the data directory is kept)
#
# Settings (environment): DCF_PG_DIR (data and socket directory, default /tmp/dcf-postgres),
# DCF_PG_PORT (default 54329, away from the usual 5432), DCF_PG_DB (dcf_test),
# DCF_PG_USER (dcf), DCF_PG_PASSWORD (a fixed test password: the server only listens on
# 127.0.0.1, so it is no secret).
set -euo pipefail

dir=${DCF_PG_DIR:-/tmp/dcf-postgres}
port=${DCF_PG_PORT:-54329}
db=${DCF_PG_DB:-dcf_test}
user=${DCF_PG_USER:-dcf}
password=${DCF_PG_PASSWORD:-dcf-test-password}

bindir=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
if [ -z "$bindir" ] || [ ! -x "$bindir/initdb" ]; then
  echo "start-postgres: no PostgreSQL server found (apt-get install postgresql)" >&2
  exit 1
fi

# Run a command as the cluster's owner.
if [ "$(id -u)" -eq 0 ]; then
  owner=postgres
  as_owner() { runuser -u postgres -- "$@"; }
else
  owner=$(id -un)
  as_owner() { "$@"; }
fi

data="$dir/data"
if [ "${1:-start}" = "stop" ]; then
  if [ -f "$data/postmaster.pid" ]; then
    as_owner "$bindir/pg_ctl" -D "$data" -m fast -w stop
  fi
  exit 0
fi

mkdir -p "$dir"
chown "$owner" "$dir"
chmod 700 "$dir"

if [ ! -f "$data/PG_VERSION" ]; then
  # Local socket connections (the setup below) are trusted; TCP needs the password.
  as_owner "$bindir/initdb" -D "$data" -U postgres --auth-local=trust \
    --auth-host=scram-sha-256 -E UTF8 --locale=C.UTF-8 >"$dir/initdb.log"
fi

# pg_ctl hands -o to postgres through a shell, which would split a folder holding a space:
# the socket folder is single-quoted there (a quote in it written '\'').
socket_dir="'${dir//\'/\'\\\'\'}'"
if ! as_owner "$bindir/pg_isready" -q -h "$dir" -p "$port"; then
  as_owner "$bindir/pg_ctl" -D "$data" -l "$dir/server.log" -w -t 60 \
    -o "-p $port -k $socket_dir -c listen_addresses=127.0.0.1 -c max_connections=100" start >/dev/null
fi

psql_su() { as_owner "$bindir/psql" -h "$dir" -p "$port" -U postgres -d postgres -qtA "$@"; }
if [ "$(psql_su -c "SELECT 1 FROM pg_roles WHERE rolname = '$user'")" != "1" ]; then
  psql_su -c "CREATE ROLE \"$user\" LOGIN PASSWORD '$password'"
fi
if [ "$(psql_su -c "SELECT 1 FROM pg_database WHERE datname = '$db'")" != "1" ]; then
  psql_su -c "CREATE DATABASE \"$db\" OWNER \"$user\""
fi

url="postgresql://$user:$password@127.0.0.1:$port/$db"
printf 'export DCF_TEST_POSTGRES_URL=%q\n' "$url" >"$dir/url.env"
chmod 644 "$dir/url.env"
echo "$url"

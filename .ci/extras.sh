#!/usr/bin/env bash
# What the store, browser, durability and GDAL tests need beyond the Python packages:
# a PostgreSQL server on loopback, Debian's Chromium and gdal-bin (ogrinfo, ogr2ogr), plus psycopg
# and Playwright (Python).
#
# Used as   eval "$(bash .ci/extras.sh)"   : everything is logged to stderr, and stdout is
# only the export line(s) for the tests (REGIONMAP_TEST_POSTGRES_URL, REGIONMAP_TEST_CHROMIUM).
# Playwright never downloads a browser here (no internet): the tests launch /usr/bin/chromium.
set -euo pipefail
exec 3>&1 1>&2

export DEBIAN_FRONTEND=noninteractive
pg_bin() { ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1; }
need=()
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v ogrinfo >/dev/null 2>&1 || need+=(gdal-bin)
[ -n "$(pg_bin)" ] && [ -x "$(pg_bin)/initdb" ] || need+=(postgresql)
if [ "${#need[@]}" -gt 0 ]; then
  echo "extras: apt-get install ${need[*]}"
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
python -m pip install -q 'psycopg[binary]>=3.1' 'playwright>=1.44'

# PostgreSQL: a throw-away cluster owned by the postgres user, on a free loopback port
bin="$(pg_bin)"
id postgres >/dev/null 2>&1 || useradd --system --no-create-home postgres
data="$(mktemp -d /tmp/regionmap-pg.XXXXXX)"
chown postgres: "$data"
port="$(python -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
su postgres -s /bin/sh -c "'$bin/initdb' -D '$data/db' -A trust -U postgres -E UTF8 >/dev/null"
# 3>&- : the server must not hold the caller's $(...) pipe open, or eval would wait for it forever
su postgres -s /bin/sh -c "'$bin/pg_ctl' -D '$data/db' -l '$data/log' -w -o \"-c listen_addresses=127.0.0.1 -p $port -k '$data'\" start >/dev/null" 3>&-
su postgres -s /bin/sh -c "'$bin/createdb' -h 127.0.0.1 -p $port -U postgres regionmap_test"
url="postgresql+psycopg://postgres@127.0.0.1:$port/regionmap_test"
python - "$url" <<'PY'
import sys
import sqlalchemy
with sqlalchemy.create_engine(sys.argv[1]).connect() as c:
    print("extras: PostgreSQL", c.exec_driver_sql("show server_version").scalar(), "at", sys.argv[1])
PY
echo "extras: its data is in $data; stop it with: su postgres -s /bin/sh -c \"$bin/pg_ctl -D $data/db stop\""
chromium --version 2>/dev/null || true
echo "export REGIONMAP_TEST_POSTGRES_URL='$url' REGIONMAP_TEST_CHROMIUM=/usr/bin/chromium" >&3

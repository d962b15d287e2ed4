"""A real PostgreSQL server for the tests: Debian's ``postgresql`` package, a new cluster in a
temporary folder (initdb), started on a free loopback port (pg_ctl), stopped and removed after.

As root (CI, the project's machines) the server runs as the package's ``postgres`` user, as
PostgreSQL refuses to run as root. Where no server can be started, ``PostgresServer.start`` raises
``PostgresUnavailable``; the fixture turns that into a failure under CI (``CI`` set) and a skip
with the reason elsewhere (``make system`` installs the package).
"""
from __future__ import annotations

import glob
import os
import pwd
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from tests.service.servers import free_port

SUPERUSER = "postgres"


class PostgresUnavailable(RuntimeError):
    pass


def server_binaries() -> Path | None:
    """The folder holding ``initdb`` and ``pg_ctl``: on PATH, else Debian's newest
    ``/usr/lib/postgresql/<major>/bin``."""
    on_path = shutil.which("pg_ctl")
    if on_path and shutil.which("initdb"):
        return Path(on_path).resolve().parent
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_ctl"), key=lambda p: int(Path(p).parts[-3]))
    return Path(found[-1]).parent if found else None


class PostgresServer:
    """``start()`` / ``stop()``; ``url(database)`` is a SQLAlchemy URL on 127.0.0.1:``port``."""

    def __init__(self) -> None:
        self.port = free_port()
        self.root: Path | None = None
        self.bin: Path | None = None
        self.user: pwd.struct_passwd | None = None
        self._created = 0

    def _run(self, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        kw = {"user": self.user.pw_uid, "group": self.user.pw_gid, "extra_groups": []} if self.user else {}
        return subprocess.run(list(args), capture_output=True, text=True, timeout=timeout, check=False,
                              env={"PATH": os.environ.get("PATH", ""), "LC_ALL": "C.UTF-8"}, **kw)

    def start(self) -> PostgresServer:
        self.bin = server_binaries()
        if self.bin is None:
            raise PostgresUnavailable("no PostgreSQL server (initdb, pg_ctl) is installed: `make system` "
                                      "(apt-get install postgresql)")
        if os.geteuid() == 0:
            try:
                self.user = pwd.getpwnam(SUPERUSER)
            except KeyError:
                raise PostgresUnavailable("running as root, and there is no 'postgres' user to run the "
                                          "server as") from None
        self.root = Path(tempfile.mkdtemp(prefix="image2mesh-pg-"))
        if self.user:
            os.chown(self.root, self.user.pw_uid, self.user.pw_gid)
        data, log = self.root / "data", self.root / "server.log"
        r = self._run(str(self.bin / "initdb"), "-D", str(data), "-U", SUPERUSER, "--auth=trust", "-E", "UTF8",
                      "--no-sync")
        if r.returncode != 0:
            raise PostgresUnavailable(f"initdb failed: {r.stderr.strip()[-2000:]}")
        options = (f"-p {self.port} -c listen_addresses=127.0.0.1 -k {self.root} -c fsync=off "
                   "-c synchronous_commit=off -c full_page_writes=off -c max_connections=200")
        r = self._run(str(self.bin / "pg_ctl"), "-D", str(data), "-l", str(log), "-o", options, "-w", "-t", "60",
                      "start")
        if r.returncode != 0:
            text = log.read_text() if log.exists() else ""
            raise PostgresUnavailable(f"pg_ctl start failed: {r.stdout.strip()} {r.stderr.strip()} {text[-2000:]}")
        return self

    def url(self, database: str = "postgres") -> str:
        return f"postgresql://{SUPERUSER}@127.0.0.1:{self.port}/{database}"

    def create_database(self, prefix: str = "t") -> str:
        """A new empty database; its URL."""
        import psycopg

        self._created += 1
        name = f"{prefix}_{os.getpid()}_{self._created}_{int(time.time() * 1000) % 100000}"
        with psycopg.connect(f"host=127.0.0.1 port={self.port} user={SUPERUSER} dbname=postgres",
                             autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        if self.root is None or self.bin is None:
            return
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.root / "data"), "-m", "immediate", "-w", "stop")
        shutil.rmtree(self.root, ignore_errors=True)
        self.root = None

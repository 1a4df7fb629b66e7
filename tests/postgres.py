"""A PostgreSQL server from Debian's package for the history tests, started
in a temporary folder on a Unix socket only (no TCP port), as the `postgres`
user when the tests run as root (initdb refuses root), and stopped after."""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import tempfile
import uuid


def _bin(name: str) -> str:
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}")) or [shutil.which(name)]
    if not found[-1]:
        raise RuntimeError(
            f"PostgreSQL's {name} is not installed: apt-get install postgresql (.ci/run does)"
        )
    return found[-1]


class Server:
    def __init__(self) -> None:
        self.folder = tempfile.mkdtemp(prefix="hsa-pg-")
        self.data = os.path.join(self.folder, "data")
        root = os.geteuid() == 0
        self._as = ["runuser", "-u", "postgres", "--"] if root else []
        if root:
            shutil.chown(self.folder, "postgres")
            os.chmod(self.folder, 0o755)
        self._run(_bin("initdb"), "-D", self.data, "-U", "hsa", "--auth=trust", "-E", "UTF8")
        self._run(_bin("pg_ctl"), "-D", self.data, "-w", "-l", os.path.join(self.folder, "log"),
                  "-o", f"-k {self.folder} -c listen_addresses='' -c fsync=off", "start")

    def _run(self, *command: str) -> None:
        subprocess.run([*self._as, *command], check=True, capture_output=True, timeout=120)

    def new_database(self) -> str:
        """The SQLAlchemy URL of a new, empty database."""
        name = "h" + uuid.uuid4().hex[:12]
        self._run(_bin("createdb"), "-h", self.folder, "-U", "hsa", name)
        return f"postgresql+psycopg://hsa@/{name}?host={self.folder}"

    def stop(self) -> None:
        self._run(_bin("pg_ctl"), "-D", self.data, "-m", "fast", "-w", "stop")
        shutil.rmtree(self.folder, ignore_errors=True)

"""CPU time and peak memory of a process tree, read from /proc (Linux).

The parsers are pure (text in, numbers out); ``TreeMonitor`` polls /proc in a thread. A process's
CPU time is utime + stime of /proc/<pid>/stat; its peak memory is VmHWM of /proc/<pid>/status (the
kernel's own high-water mark, so polling late still sees the peak). A process is counted with the
last values seen before it exited: the CPU spent after the last poll is missed (at most one poll
period per process).
"""
from __future__ import annotations

import dataclasses
import os
import pathlib
import threading
from typing import Callable, Dict, Iterable, Mapping, Optional, Set

CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
PROC = pathlib.Path("/proc")


@dataclasses.dataclass(frozen=True)
class ProcStat:
    pid: int
    command: str
    ppid: int
    cpu_ticks: int  # utime + stime
    system_ticks: int = 0  # stime alone: the kernel working for the process (copies, I/O)


def parse_proc_stat(text: str) -> ProcStat:
    """/proc/<pid>/stat. The command (field 2) is in parentheses and may itself hold ') ' or spaces."""
    open_paren, close_paren = text.index("("), text.rindex(")")
    fields = text[close_paren + 2:].split()
    # fields[0] is field 3 (state): ppid is field 4, utime 14, stime 15
    return ProcStat(pid=int(text[:open_paren]), command=text[open_paren + 1:close_paren], ppid=int(fields[1]),
                    cpu_ticks=int(fields[11]) + int(fields[12]), system_ticks=int(fields[12]))


def parse_vm_hwm_bytes(status_text: str) -> int:
    """Peak resident set size (VmHWM) from /proc/<pid>/status; 0 for a kernel thread or zombie."""
    for line in status_text.splitlines():
        if line.startswith("VmHWM:"):
            value, unit = line.split()[1:3]
            if unit != "kB":
                raise ValueError(f"VmHWM in unexpected unit {unit!r}")
            return int(value) * 1024
    return 0


def descendants(root_pid: int, parent_of: Mapping[int, int]) -> Set[int]:
    """root_pid and every process below it, from a pid -> ppid map."""
    children: Dict[int, list] = {}
    for pid, ppid in parent_of.items():
        children.setdefault(ppid, []).append(pid)
    found, todo = set(), [root_pid]
    while todo:
        pid = todo.pop()
        if pid in found:
            continue
        found.add(pid)
        todo.extend(children.get(pid, ()))
    return found


def ticks_to_s(ticks: int) -> float:
    return ticks / CLOCK_TICKS_PER_S


@dataclasses.dataclass
class TreeUsage:
    """What a TreeMonitor saw: per pid the last CPU ticks, peak RSS and command."""

    cpu_ticks: Dict[int, int] = dataclasses.field(default_factory=dict)
    peak_rss_bytes: Dict[int, int] = dataclasses.field(default_factory=dict)
    commands: Dict[int, str] = dataclasses.field(default_factory=dict)
    system_ticks: Dict[int, int] = dataclasses.field(default_factory=dict)

    def update(self, stat: ProcStat, hwm_bytes: int) -> None:
        self.cpu_ticks[stat.pid] = max(stat.cpu_ticks, self.cpu_ticks.get(stat.pid, 0))
        self.system_ticks[stat.pid] = max(stat.system_ticks, self.system_ticks.get(stat.pid, 0))
        self.peak_rss_bytes[stat.pid] = max(hwm_bytes, self.peak_rss_bytes.get(stat.pid, 0))
        self.commands[stat.pid] = stat.command

    def cpu_s(self, exclude: Iterable[int] = ()) -> float:
        skip = set(exclude)
        return ticks_to_s(sum(t for pid, t in self.cpu_ticks.items() if pid not in skip))

    def system_s(self, exclude: Iterable[int] = ()) -> float:
        """The kernel's share of cpu_s."""
        skip = set(exclude)
        return ticks_to_s(sum(t for pid, t in self.system_ticks.items() if pid not in skip))

    def cpu_s_by_command(self, exclude: Iterable[int] = ()) -> Dict[str, float]:
        """CPU seconds per command name (processes of one name summed)."""
        skip = set(exclude)
        per: Dict[str, float] = {}
        for pid, ticks in self.cpu_ticks.items():
            if pid not in skip:
                command = self.commands.get(pid, "?")
                per[command] = per.get(command, 0.0) + ticks_to_s(ticks)
        return per

    def peak_rss_sum_bytes(self, exclude: Iterable[int] = ()) -> int:
        """Sum over the processes of each one's peak: an upper bound of the tree's simultaneous peak
        (exact for a single process)."""
        skip = set(exclude)
        return sum(b for pid, b in self.peak_rss_bytes.items() if pid not in skip)

    def processes(self, exclude: Iterable[int] = ()) -> Dict[int, str]:
        skip = set(exclude)
        return {pid: cmd for pid, cmd in self.commands.items() if pid not in skip}


def _read(path: pathlib.Path) -> Optional[str]:
    try:
        return path.read_text()
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return None  # the process exited between listing and reading


def read_process_table(proc: pathlib.Path = PROC) -> Dict[int, ProcStat]:
    table = {}
    for entry in proc.iterdir():
        if entry.name.isdigit():
            text = _read(entry / "stat")
            if text:
                stat = parse_proc_stat(text)
                table[stat.pid] = stat
    return table


class TreeMonitor:
    """Polls the process tree under root_pid every period_s until stopped (a context manager).

    A full /proc scan (a few ms on a loaded machine) finds new processes every ``rescan_polls``-th
    poll; in between only the known processes are read, to keep the monitor's own load small.
    """

    def __init__(self, root_pid: int, period_s: float = 0.1, rescan_polls: int = 5,
                 read_table: Callable[[], Dict[int, ProcStat]] = read_process_table,
                 read_stat: Callable[[int], Optional[ProcStat]] = None,
                 read_hwm: Callable[[int], int] = None):
        self.root_pid = root_pid
        self.period_s = period_s
        self.rescan_polls = max(1, rescan_polls)
        self.usage = TreeUsage()
        self._polls = 0
        self._tree: Set[int] = set()
        self._read_table = read_table
        self._read_stat = read_stat or _read_stat
        self._read_hwm = read_hwm or (lambda pid: parse_vm_hwm_bytes(_read(PROC / str(pid) / "status") or ""))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def poll(self) -> None:
        if self._polls % self.rescan_polls == 0:
            table = self._read_table()
            self._tree = {pid for pid in descendants(self.root_pid, {p: s.ppid for p, s in table.items()})
                          if pid in table}
            stats = {pid: table[pid] for pid in self._tree}
        else:
            stats = {pid: self._read_stat(pid) for pid in self._tree}
        self._polls += 1
        for pid, stat in stats.items():
            if stat is not None:
                self.usage.update(stat, self._read_hwm(pid))

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.poll()
            self._stop.wait(self.period_s)

    def __enter__(self) -> "TreeMonitor":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def _read_stat(pid: int) -> Optional[ProcStat]:
    text = _read(PROC / str(pid) / "stat")
    return parse_proc_stat(text) if text else None


def bytes_on_disk(path) -> Dict[str, int]:
    """{"apparent": sum of file sizes, "allocated": blocks the files occupy, "files": count} under path."""
    apparent = allocated = files = 0
    root = pathlib.Path(path)
    entries = [root] if root.is_file() else (p for p in root.rglob("*") if p.is_file() and not p.is_symlink())
    for entry in entries:
        info = entry.stat()
        apparent += info.st_size
        allocated += info.st_blocks * 512
        files += 1
    return {"apparent": apparent, "allocated": allocated, "files": files}

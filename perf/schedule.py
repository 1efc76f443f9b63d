"""Predict a workflow run's wall time on N nodes from a finished run's record.

The input is a Snakemake job listing: the log of a finished run
(`.snakemake/log/<date>.snakemake.log`) or the output of
`snakemake --dry-run --forceall` saved to a file. Each job's block gives its rule,
jobid, input, output, benchmark file and threads; a job depends on every job that
writes one of its inputs. A job's duration is the `s` column (wall seconds; or
`--column cpu_time`) of its benchmark file (the mean if the file holds repeats), read
under `--run-dir`. A job without a
benchmark record takes the time between its start and its `Finished jobid` line in
the log (1 s resolution), and `--default-seconds` if the listing has no times (a
dry run).

What it models (list scheduling, as Snakemake's scheduler does it):
- a job is ready when all the jobs it depends on have finished;
- whenever a slot is free, the ready jobs start in order of priority: the rule's
  `priority:` first, then the longest remaining path from the job to the end of the
  run (its own time, latency included, plus its longest chain of dependants), ties
  by jobid; a job that does not fit is passed over for one that does (backfill);
- cluster mode (the default): N nodes. Without `--cores-per-node` a node runs one
  job at a time (each node has the cores its job asks for); with it a node runs jobs
  while their threads add up to at most that many cores. A submitted job holds its
  slot for `--latency` seconds (sbatch, the queue wait, the status polling) and then
  its duration, as `snakemake --jobs N` counts submitted jobs. The local rules
  (`--local-rules`, by default read from `workflow/rules/cluster.smk`) run on the
  submitting machine instead, on `--local-cores` cores, without latency;
- local mode (`--local`): each N is one machine with N cores (`snakemake --cores
  N`), every rule runs on it, a job's threads are capped at N, latency 0 unless
  given.

Not modelled: job groups (one submission for several jobs), jobs slowing each other
on a shared machine, Snakemake's own start-up (DAG building, add it with
`--startup`), memory limits, retries. Durations are those of the recorded run, so
a job that ran with 2 threads there is taken at that time whatever N is.

Examples (the run's directory is found from the log's path, or give --run-dir):

    python perf/schedule.py RUN/.snakemake/log/DATE.snakemake.log
    python perf/schedule.py RUN/.snakemake/log/DATE.snakemake.log --local --nodes 1 2
    snakemake --dry-run --forceall ... > plan.txt
    python perf/schedule.py plan.txt --run-dir RUN --default-seconds 5
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import heapq
import re
from collections.abc import Iterable, Sequence
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODE_COUNTS = (1, 2, 4, 8, 16, 64)

_TIMESTAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$")
_RULE = re.compile(r"^\s*(?:local)?(?:rule|checkpoint) (\w+):$")  # indented in a group
_FIELD = re.compile(r"^\s+(\w+): (.*)$")
_FINISHED = re.compile(r"^Finished jobid: (\d+)")
_ELAPSED = re.compile(r"^Elapsed time: (?:(\d+) days?, )?(\d+):(\d\d):(\d\d(?:\.\d+)?)$", re.M)


@dataclasses.dataclass
class Job:
    """One job of the listing; `seconds` is filled in by `assign_durations`."""

    jobid: int
    rule: str
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    benchmark: str | None = None
    threads: int = 1
    priority: int = 0
    wildcards: str = ""
    started: datetime | None = None
    finished: datetime | None = None
    seconds: float | None = None
    source: str = ""

    @property
    def label(self) -> str:
        return f"{self.rule}[{self.wildcards}]" if self.wildcards else self.rule


def _paths(value: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in value.split(", ") if p.strip())


def parse_jobs(text: str) -> dict[int, Job]:
    """The job blocks of a Snakemake log or dry-run listing, by jobid."""
    jobs: dict[int, Job] = {}
    stamp: datetime | None = None
    current: dict | None = None

    def close() -> None:
        if current is not None and "jobid" in current:
            job = Job(**current)
            jobs[job.jobid] = job

    for line in text.splitlines():
        if m := _TIMESTAMP.match(line):
            stamp = datetime.strptime(" ".join(m.group(1).split()), "%a %b %d %H:%M:%S %Y")
            continue
        if m := _RULE.match(line):
            close()
            current = {"rule": m.group(1), "started": stamp}
            continue
        if current is not None and (m := _FIELD.match(line)):
            key, value = m.groups()
            if key in ("input", "output"):
                current[key + "s"] = _paths(value)
            elif key == "benchmark":
                current["benchmark"] = value.strip()
            elif key in ("jobid", "threads", "priority"):
                current[key] = int(value)
            elif key == "wildcards":
                current["wildcards"] = value.strip()
            continue
        close()
        current = None
        if (m := _FINISHED.match(line)) and int(m.group(1)) in jobs:
            jobs[int(m.group(1))].finished = stamp
    close()
    return jobs


def recorded_wall(text: str, jobs: dict[int, Job]) -> str | None:
    """What the log says the run took: Snakemake's elapsed time and the job span."""
    parts = []
    if m := _ELAPSED.search(text):
        days, h, mi, s = m.groups()
        elapsed = int(days or 0) * 86400 + int(h) * 3600 + int(mi) * 60 + float(s)
        parts.append(f"elapsed {elapsed:.1f} s (Snakemake's, DAG building included)")
    starts = [j.started for j in jobs.values() if j.started]
    ends = [j.finished for j in jobs.values() if j.finished]
    if starts and ends:
        span = (max(ends) - min(starts)).total_seconds()
        parts.append(f"first job start to last job end {span:.0f} s")
    return "recorded run: " + ", ".join(parts) if parts else None


def dependencies(jobs: dict[int, Job]) -> dict[int, set[int]]:
    """For each job, the jobs that write one of its inputs."""
    producer = {path: job.jobid for job in jobs.values() for path in job.outputs}
    return {job.jobid: {producer[p] for p in job.inputs if p in producer} - {job.jobid} for job in jobs.values()}


def read_benchmark(path: Path, column: str = "s") -> float:
    """Mean of a column of a Snakemake benchmark TSV (`s`: wall seconds)."""
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    if not rows:
        raise ValueError(f"{path}: no benchmark rows")
    return sum(float(row[column]) for row in rows) / len(rows)


def assign_durations(jobs: dict[int, Job], run_dir: Path, default_seconds: float, column: str = "s") -> None:
    """Fill `seconds` and `source`: benchmark file, log times, or the default."""
    for job in jobs.values():
        bench = run_dir / job.benchmark if job.benchmark else None
        if bench is not None and bench.is_file():
            job.seconds, job.source = read_benchmark(bench, column), "benchmark"
        elif job.started is not None and job.finished is not None:
            job.seconds = (job.finished - job.started).total_seconds()
            job.source = "log"
        else:
            job.seconds, job.source = default_seconds, "default"


@dataclasses.dataclass(frozen=True)
class Machine:
    """Where jobs run: `nodes` nodes of `cores` cores (None: one job per node)."""

    nodes: int
    cores: int | None
    latency: float
    local_rules: frozenset[str] = frozenset()
    local_cores: int = 1

    def is_local(self, job: Job) -> bool:
        return job.rule in self.local_rules

    def cost(self, job: Job) -> float:
        return job.seconds + (0.0 if self.is_local(job) else self.latency)

    def need(self, job: Job) -> int:
        limit = self.local_cores if self.is_local(job) else self.cores
        if limit is None:
            return 1
        return max(1, min(job.threads, limit))


def remaining_path(jobs: dict[int, Job], deps: dict[int, set[int]], cost) -> dict[int, float]:
    """Longest path from each job to the end of the run, the job itself included."""
    dependants: dict[int, list[int]] = {j: [] for j in jobs}
    for j, ds in deps.items():
        for d in ds:
            dependants[d].append(j)
    memo: dict[int, float] = {}
    for start in topological_order(deps, reverse=True):
        memo[start] = cost(jobs[start]) + max((memo[k] for k in dependants[start]), default=0.0)
    return memo


def topological_order(deps: dict[int, set[int]], reverse: bool = False) -> list[int]:
    """Jobs in an order where each comes after those it depends on."""
    indegree = {j: len(ds) for j, ds in deps.items()}
    dependants: dict[int, list[int]] = {j: [] for j in deps}
    for j, ds in deps.items():
        for d in ds:
            dependants[d].append(j)
    ready = sorted(j for j, n in indegree.items() if n == 0)
    order: list[int] = []
    while ready:
        j = ready.pop(0)
        order.append(j)
        for k in sorted(dependants[j]):
            indegree[k] -= 1
            if indegree[k] == 0:
                ready.append(k)
    if len(order) != len(deps):
        raise ValueError("the job listing has a dependency cycle")
    return order[::-1] if reverse else order


def critical_path(jobs: dict[int, Job], deps: dict[int, set[int]], cost) -> list[int]:
    """The longest chain of jobs (by `cost`), first job first."""
    rest = remaining_path(jobs, deps, cost)
    dependants: dict[int, list[int]] = {j: [] for j in jobs}
    for j, ds in deps.items():
        for d in ds:
            dependants[d].append(j)
    roots = [j for j in jobs if not deps[j]]
    path = [max(roots, key=lambda j: (rest[j], -j))]
    while dependants[path[-1]]:
        path.append(max(dependants[path[-1]], key=lambda j: (rest[j], -j)))
    return path


def simulate(jobs: dict[int, Job], deps: dict[int, set[int]], machine: Machine) -> float:
    """Wall time of a list schedule of the jobs on `machine` (seconds)."""
    priority = remaining_path(jobs, deps, machine.cost)
    waiting = {j: set(ds) for j, ds in deps.items()}
    dependants: dict[int, list[int]] = {j: [] for j in jobs}
    for j, ds in deps.items():
        for d in ds:
            dependants[d].append(j)
    capacity = machine.cores if machine.cores is not None else 1
    free = [capacity] * machine.nodes
    local_free = machine.local_cores
    ready = [j for j, ds in waiting.items() if not ds]
    running: list[tuple[float, int, int]] = []  # (end, jobid, node or -1)
    now = 0.0
    done = 0
    while done < len(jobs):
        ready.sort(key=lambda j: (-jobs[j].priority, -priority[j], j))
        for j in list(ready):
            need = machine.need(jobs[j])
            if machine.is_local(jobs[j]):
                if need > local_free:
                    continue
                local_free -= need
                node = -1
            else:
                node = next((n for n, f in enumerate(free) if f >= need), None)
                if node is None:
                    continue
                free[node] -= need
            ready.remove(j)
            heapq.heappush(running, (now + machine.cost(jobs[j]), j, node))
        if not running:
            raise ValueError(f"job {ready[0]} needs more cores than a node has")
        now, j, node = heapq.heappop(running)
        finished = [(j, node)]
        while running and running[0][0] == now:
            _, j2, n2 = heapq.heappop(running)
            finished.append((j2, n2))
        for j, node in finished:
            done += 1
            if node < 0:
                local_free += machine.need(jobs[j])
            else:
                free[node] += machine.need(jobs[j])
            for k in dependants[j]:
                waiting[k].discard(j)
                if not waiting[k]:
                    ready.append(k)
    return now


def read_local_rules(path: Path) -> frozenset[str]:
    """The rule names of the `localrules:` directive of a .smk file."""
    text = path.read_text()
    match = re.search(r"^localrules:\s*((?:\s*\w+,?)+)", text, re.MULTILINE)
    if match is None:
        return frozenset()
    return frozenset(re.findall(r"\w+", match.group(1)))


def _fmt(seconds: float) -> str:
    minutes, rest = divmod(seconds, 60)
    return f"{seconds:8.1f} s ({int(minutes)} min {rest:04.1f} s)"


def report(
    jobs: dict[int, Job],
    deps: dict[int, set[int]],
    machines: Sequence[Machine],
    startup: float,
    names: str,
) -> str:
    """The table of predicted wall times and the critical path, as text."""
    lines = []
    total = sum(j.seconds for j in jobs.values())
    sources: dict[str, list[str]] = {}
    for job in jobs.values():
        sources.setdefault(job.source, []).append(job.label)
    lines.append(f"{len(jobs)} jobs, {total:.1f} s of job time")
    for source, labels in sorted(sources.items()):
        shown = ", ".join(sorted(set(labels))[:12])
        more = " ..." if len(set(labels)) > 12 else ""
        lines.append(f"  durations from {source}: {len(labels)} jobs ({shown}{more})")
    if machines[0].local_rules:
        n_local = sum(machines[0].is_local(j) for j in jobs.values())
        lines.append(
            f"  {n_local} jobs of local rules on the submitting machine "
            f"({machines[0].local_cores} cores, no latency), "
            f"{len(jobs) - n_local} submitted"
        )
    lines.append(f"  latency {machines[0].latency:g} s per submitted job, start-up {startup:g} s")
    lines.append("")
    lines.append(f"{names:>6} | predicted wall time")
    lines.append("-------+--------------------------")
    for machine in machines:
        wall = startup + simulate(jobs, deps, machine)
        size = machine.cores if names == "cores" else machine.nodes
        lines.append(f"{size:>6} | {_fmt(wall)}")
    cost = machines[-1].cost
    path = critical_path(jobs, deps, cost)
    lines.append("")
    lines.append("critical path (no run on any number of nodes is shorter):")
    for j in path:
        job = jobs[j]
        extra = cost(job) - job.seconds
        lat = f" + {extra:g} s latency" if extra else ""
        lines.append(f"  {job.seconds:8.1f} s{lat}  {job.label}")
    lines.append(f"  total {_fmt(startup + sum(cost(jobs[j]) for j in path)).strip()}")
    return "\n".join(lines)


def parse_args(argv: Iterable[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("listing", type=Path, help="Snakemake log of the run, or a saved dry-run listing")
    parser.add_argument(
        "--run-dir",
        type=Path,
        help="the run's working directory, where the benchmark paths point "
        "(default: two levels above a .snakemake/log/ file, else the current one)",
    )
    parser.add_argument(
        "--nodes",
        type=int,
        nargs="+",
        default=list(NODE_COUNTS),
        help="the node counts (with --local: core counts) to predict (default: 1 2 4 8 16 64)",
    )
    parser.add_argument(
        "--latency",
        type=float,
        help="seconds from submitting a job to its start (default 5; 0 with --local)",
    )
    parser.add_argument(
        "--cores-per-node",
        type=int,
        help="cores of a node; jobs share a node up to them (default: one job a node)",
    )
    parser.add_argument(
        "--local",
        action="store_true",
        help="a local run: each N is one machine with N cores, no local rules",
    )
    parser.add_argument(
        "--local-rules",
        nargs="*",
        help="rules that run on the submitting machine (default: the localrules of workflow/rules/cluster.smk)",
    )
    parser.add_argument("--local-cores", type=int, default=2, help="cores for the local rules (default 2)")
    parser.add_argument(
        "--default-seconds",
        type=float,
        default=0.0,
        help="duration of a job with neither benchmark record nor log times (default 0)",
    )
    parser.add_argument(
        "--column",
        default="s",
        help="benchmark column taken as a job's time: s (wall, the default) or "
        "cpu_time (the CPU seconds: an unloaded node's time for a one-thread job "
        "measured on a busy machine)",
    )
    parser.add_argument(
        "--startup",
        type=float,
        default=0.0,
        help="seconds added before the first job, e.g. Snakemake building the DAG",
    )
    return parser.parse_args(argv)


def default_run_dir(listing: Path) -> Path:
    parts = listing.resolve().parts
    if len(parts) > 3 and parts[-3:-1] == (".snakemake", "log"):
        return Path(*parts[:-3])
    return Path.cwd()


def machines_from_args(args: argparse.Namespace) -> list[Machine]:
    if args.local:
        latency = 0.0 if args.latency is None else args.latency
        return [Machine(nodes=1, cores=n, latency=latency) for n in args.nodes]
    if args.local_rules is None:
        local = read_local_rules(ROOT / "workflow" / "rules" / "cluster.smk")
    else:
        local = frozenset(args.local_rules)
    latency = 5.0 if args.latency is None else args.latency
    return [
        Machine(
            nodes=n,
            cores=args.cores_per_node,
            latency=latency,
            local_rules=local,
            local_cores=args.local_cores,
        )
        for n in args.nodes
    ]


def main(argv: Iterable[str] | None = None) -> None:
    args = parse_args(argv)
    text = args.listing.read_text()
    jobs = parse_jobs(text)
    if not jobs:
        raise SystemExit(f"{args.listing}: no Snakemake job blocks found")
    run_dir = args.run_dir or default_run_dir(args.listing)
    assign_durations(jobs, run_dir, args.default_seconds, args.column)
    deps = dependencies(jobs)
    names = "cores" if args.local else "nodes"
    print(report(jobs, deps, machines_from_args(args), args.startup, names))
    if recorded := recorded_wall(text, jobs):
        print(recorded)


if __name__ == "__main__":
    main()

"""DAgger over sequences of a sensors-only expert: the recurrent student ``il-sensors``.

The oracle cannot teach a sensors-only student: it reads the whole map, so its labels are
not a function of what the student can know. The expert here is ``tangent-bug``
(:class:`hvff_gym.policies.bug.tangent_bug.TangentBugPolicy`), which reads the ranges,
``info["pose"]`` and ``info["goal"]``, and of the known map only the robot's size, the
drive limits and the sensor's range (never an obstacle): its decisions are a function of
the episode's observations so far.

**The expert follows the student's trajectory.** TangentBug is stateful (its memory of
sensed points, its mode, ``d_followed``, the heuristic's minimum). The expert runs beside
the student on the same observation stream: it is reset with the episode and
:meth:`~TangentBugPolicy.act` is called on *every* step, whoever drives, so its memory and
mode are updated from the states actually visited, and its action on that step is the
label. Its state is thus what TangentBug would hold had it observed this trajectory (the
trajectory it would have driven only when it drove throughout); no re-planning is needed,
since nothing in it refers to a plan that the student could leave.

DAgger (Ross, Gordon and Bagnell 2011, Algorithm 3.1): round 0 lets the expert drive;
round ``i >= 1`` lets the mixture drive: each segment of :attr:`SensorsConfig.segment_steps`
steps is driven by the expert with probability ``beta_i`` (else by the student; whole
segments rather than single steps, so that the student's own errors have time to compound),
``beta`` decaying geometrically to 0. Every visited step is labelled and aggregated; the
student is refitted to the aggregate after each round.

The student (:class:`hvff_gym.policies.recurrent_net.RecurrentStudentNet`) reads the env's
observation only. It is fitted by truncated backpropagation through time: whole episodes
are batched (sorted by length, padded, masked) and run from a zero state through chunks of
:attr:`SensorsConfig.chunk_steps` steps, the state carried from chunk to chunk and
detached between them, exactly as it is carried at run time. The loss is the squared error
of the action plus ``aux_weight`` times the cross-entropy of an auxiliary head that
predicts the expert's mode (motion to goal, boundary following left or right), which tells
the memory what to hold.

Maps (all with the map hidden; neither expert nor student reads it anyway): the tuning
families of :mod:`hvff_gym.bench.families` (seeds below its held-out ``10**6``; never
``gap-wall``) at difficulty 1.0, ``HVFF-Random-v0``'s procedural maps at difficulty
``U(0.3, 1)`` and the same crossed by staggered walls (:mod:`baselines.imitation.maps`).
Training map seeds are ``TRAIN_MAP_SEED + k``, validation (model selection)
``VALIDATION_MAP_SEED + k``; Table 2 and the held-out split are never used.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hvff_gym import ProceduralParams, Workspace, generate_workspace
from hvff_gym.bench.families import HELD_OUT_SEED_MIN, TUNING_FAMILIES, family_workspace

TRAIN_MAP_SEED = 100_000
"""Training map ``k`` of a family has seed ``TRAIN_MAP_SEED + k`` (below the held-out split)."""

VALIDATION_MAP_SEED = 500_000
"""Validation map ``k`` of a family has seed ``VALIDATION_MAP_SEED + k``."""

EXTRA_FAMILIES = ("random", "staggered")
"""Beyond the bench's tuning families: ``HVFF-Random-v0``'s maps at a random difficulty, and
the same crossed by staggered walls."""

RESUMABLE = ("rounds", "time_budget_s")
"""Settings a resumed run may change (to extend it); every other one must be the same."""

PROGRESS_FILE = "progress.csv"
RUN_FILE = "run.json"


@dataclass(frozen=True)
class SensorsConfig:
    """A DAgger-over-sequences run.

    Attributes:
        rounds: DAgger rounds (round 0 is behaviour cloning of the expert).
        episodes_round0: Episodes of round 0.
        episodes_per_round: Episodes of every later round.
        beta0: ``beta`` of round 1; round ``i`` has ``beta0 * beta_decay**(i - 1)``,
            0 once below ``beta_min``.
        beta_decay: See ``beta0``.
        beta_min: See ``beta0``.
        segment_steps: Steps per driver choice of the mixture.
        families: Map families drawn from, with their weights.
        epochs_per_round: Passes over the aggregate after each round.
        batch_episodes: Episodes per batch.
        chunk_steps: Truncated-BPTT chunk [steps].
        learning_rate: Adam's step size.
        aux_weight: Weight of the auxiliary mode loss.
        embed_dim: See :class:`~hvff_gym.policies.recurrent_net.RecurrentArch`.
        hidden_dim: See ``RecurrentArch``.
        head_dim: See ``RecurrentArch``.
        validation_maps: Validation maps per family.
        max_episode_steps: Cap on a training episode (None: the env's limit).
        seed: Seeds every draw (maps, starts, mixture, network).
        time_budget_s: Stop starting new rounds after this much wall time (None: never).
        takeover_range_m: The expert takes over when the student drives this close to a
            sensed obstacle (range from the robot's centre [m]; None: never).
        init_from: A run folder whose finished rounds (data, student, optimizer, rows)
            this run starts from, as rounds ``0 .. k-1`` of its own (None: start afresh);
            its record is kept in ``run.json``'s ``init``.
    """

    rounds: int = 40
    episodes_round0: int = 300
    episodes_per_round: int = 150
    beta0: float = 0.6
    beta_decay: float = 0.7
    beta_min: float = 0.1
    segment_steps: int = 25
    families: dict[str, float] = field(
        default_factory=lambda: {
            **{f: 1.0 for f in TUNING_FAMILIES},
            "procedural": 1.0,
            "random": 1.0,
            "staggered": 2.0,
        }
    )
    epochs_per_round: int = 4
    batch_episodes: int = 32
    chunk_steps: int = 64
    learning_rate: float = 1e-3
    aux_weight: float = 0.1
    embed_dim: int = 128
    hidden_dim: int = 128
    head_dim: int = 128
    validation_maps: int = 5
    max_episode_steps: int | None = None
    seed: int = 0
    time_budget_s: float | None = None
    takeover_range_m: float | None = None
    init_from: str | None = None

    def __post_init__(self) -> None:
        known = (*TUNING_FAMILIES, "procedural", *EXTRA_FAMILIES)
        unknown = [f for f in self.families if f not in known]
        if unknown:
            raise ValueError(
                f"SensorsConfig.families: unknown family {unknown[0]!r} (held-out or "
                f"misspelt); valid: {', '.join(known)}"
            )
        if not self.families or min(self.families.values()) < 0:
            raise ValueError(f"SensorsConfig.families: need weights >= 0, got {self.families!r}")
        for name in ("rounds", "episodes_round0", "segment_steps", "batch_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"SensorsConfig.{name} must be >= 1, got {getattr(self, name)}")

    def beta(self, round_index: int) -> float:
        """The expert's share of the driving in ``round_index``."""
        if round_index == 0:
            return 1.0
        b = self.beta0 * self.beta_decay ** (round_index - 1)
        return b if b >= self.beta_min else 0.0


# ------------------------------------------------------------------------------ maps


def family_map(family: str, seed: int) -> Workspace:
    """The map of ``family`` with ``seed`` (below the held-out split), its obstacles hidden.

    Raises:
        ValueError: for a held-out seed or family.
    """
    if seed >= HELD_OUT_SEED_MIN:
        raise ValueError(
            f"family_map: seed {seed} is in the held-out split (>= {HELD_OUT_SEED_MIN})"
        )
    if family in ("random", "staggered"):
        rng = np.random.default_rng([seed, 0x5E25])
        difficulty = float(rng.uniform(0.3, 1.0))
        params = ProceduralParams(difficulty=difficulty)
        if family == "staggered":
            from baselines.imitation.episodes import STAGGERED_OBSTACLES
            from baselines.imitation.maps import add_staggered_walls

            params = ProceduralParams(difficulty=difficulty, obstacle_count=STAGGERED_OBSTACLES)
            ws = add_staggered_walls(generate_workspace(seed, params), rng)
        else:
            ws = generate_workspace(seed, params)
    else:
        if family not in (*TUNING_FAMILIES, "procedural"):
            raise ValueError(f"family_map: {family!r} is held out or unknown")
        ws = family_workspace(family, seed, 1.0)
    return ws.with_map_hidden()


def make_map_env(ws: Workspace, max_episode_steps: int | None = None) -> Any:
    """The benchmark's env of ``ws`` (``hvff-bench``'s custom-workspace env)."""
    from hvff_gym.bench.registry import WorkspaceSpec, make_env

    env = make_env(WorkspaceSpec(key=ws.name, workspace=ws, shipped=False))
    if max_episode_steps is not None:
        import gymnasium as gym

        env = gym.wrappers.TimeLimit(env.unwrapped, max_episode_steps)
    return env


# ------------------------------------------------------------------------------ episodes


@dataclass
class Episode:
    """One labelled episode: what the student saw, what the expert said, who drove.

    Attributes:
        obs: Observations ``(T, D)`` (the one each action was taken on).
        action: The expert's actions ``(T, 2)``.
        aux: The expert's mode class ``(T,)`` (:func:`expert_class`).
        success: The goal was reached.
        family: The map's family.
        expert_steps: Steps the expert drove.
    """

    obs: np.ndarray
    action: np.ndarray
    aux: np.ndarray
    success: bool
    family: str
    expert_steps: int


class StudentActor:
    """The student stepping one observation at a time (its state carried, zeroed at reset)."""

    def __init__(self, net: Any) -> None:
        import torch

        self.net = net
        self.torch = torch
        self.state: Any = None

    def reset(self) -> None:
        self.state = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        torch = self.torch
        with torch.inference_mode():
            x = torch.as_tensor(np.asarray(obs, dtype=np.float32)).view(1, 1, -1)
            a, _, self.state = self.net(x, self.state)
        return np.clip(a.view(-1).numpy().astype(np.float64), -1.0, 1.0)


def expert_class(policy: Any) -> int:
    """The auxiliary class of a TangentBug's current mode."""
    if policy.mode != "boundary-following":
        return 0
    return 1 if policy.follow_side == "left" else 2


def run_episode(
    env: Any,
    student: StudentActor | None,
    beta: float,
    rng: np.random.Generator,
    segment_steps: int,
    label: bool = True,
    family: str = "",
    takeover_range_m: float | None = None,
) -> Episode:
    """One episode driven by the expert/student mixture, every step labelled by the expert.

    ``student=None`` or ``beta=1`` lets the expert drive throughout; ``label=False`` (with
    ``beta=0``) runs the student alone (validation) and records no labels. With
    ``takeover_range_m``, the expert also takes over for ``segment_steps`` steps whenever
    the student drives and the nearest range reading is below it (HG-DAgger's expert
    intervention, Kelly et al. 2019): the episode goes on past the student's near-collision,
    and the states on the way into it stay labelled.
    """
    from hvff_gym.policies.bug.tangent_bug import TangentBugPolicy

    obs, info = env.reset(seed=int(rng.integers(2**31)))
    expert = TangentBugPolicy.from_env(env) if label else None
    if expert is not None:
        expert.reset(obs, info)
    if student is not None:
        student.reset()
    observations, actions, modes = [], [], []
    expert_drives = student is None or rng.random() < beta
    expert_steps = 0
    step = 0
    takeover_until = -1
    success = False
    while True:
        if step > 0 and step % segment_steps == 0:
            expert_drives = student is None or rng.random() < beta
        if (
            takeover_range_m is not None
            and expert is not None
            and not expert_drives
            and step >= takeover_until
            and float(expert.ranges_m(obs).min()) < takeover_range_m
        ):
            takeover_until = step + segment_steps
        a_expert = expert.act(obs, info) if expert is not None else None
        a_student = student.act(obs) if student is not None else None
        if label:
            assert a_expert is not None and expert is not None
            observations.append(np.asarray(obs, dtype=np.float32))
            actions.append(np.asarray(a_expert, dtype=np.float32))
            modes.append(expert_class(expert))
        if expert_drives or a_student is None or step < takeover_until:
            assert a_expert is not None
            a = a_expert
            expert_steps += 1
        else:
            a = a_student
        obs, _, terminated, truncated, info = env.step(a)
        step += 1
        if terminated or truncated:
            success = bool(info.get("is_success", False))
            break
    if not label:  # no labels: the steps are counted by an empty observation array
        d = int(np.asarray(obs).shape[0])
        return Episode(
            np.zeros((step, d), np.float32),
            np.zeros((0, 2), np.float32),
            np.zeros(0, np.int64),
            success,
            family,
            0,
        )
    return Episode(
        np.stack(observations),
        np.stack(actions),
        np.asarray(modes, dtype=np.int64),
        success,
        family,
        expert_steps,
    )


# ------------------------------------------------------------------------------ fitting


def fit(
    net: Any,
    optimizer: Any,
    episodes: list[Episode],
    cfg: SensorsConfig,
    rng: np.random.Generator,
    epochs: int,
) -> float:
    """Truncated BPTT over whole episodes, ``epochs`` passes; the last pass's mean loss."""
    import torch

    net.train()
    order = np.argsort([len(e.obs) for e in episodes], kind="stable")
    batches = [order[i : i + cfg.batch_episodes] for i in range(0, len(order), cfg.batch_episodes)]
    mean_loss = math.nan
    for _ in range(epochs):
        total, count = 0.0, 0
        for b in rng.permutation(len(batches)):
            group = [episodes[int(i)] for i in batches[b]]
            t_max = max(len(e.obs) for e in group)
            d = group[0].obs.shape[1]
            obs = np.zeros((len(group), t_max, d), np.float32)
            act = np.zeros((len(group), t_max, 2), np.float32)
            aux = np.zeros((len(group), t_max), np.int64)
            mask = np.zeros((len(group), t_max), np.float32)
            for k, e in enumerate(group):
                n = len(e.obs)
                obs[k, :n], act[k, :n], aux[k, :n], mask[k, :n] = e.obs, e.action, e.aux, 1.0
            o, a, x, m = (torch.from_numpy(v) for v in (obs, act, aux, mask))
            state = None
            for t0 in range(0, t_max, cfg.chunk_steps):
                sl = slice(t0, t0 + cfg.chunk_steps)
                mc = m[:, sl]
                n_valid = float(mc.sum())
                if n_valid == 0:
                    break
                pred, logits, state = net(o[:, sl], state)
                state = state.detach()
                se = ((pred - a[:, sl]) ** 2).sum(-1)
                loss = (se * mc).sum() / n_valid
                if cfg.aux_weight > 0:
                    ce = torch.nn.functional.cross_entropy(
                        logits.reshape(-1, logits.shape[-1]), x[:, sl].reshape(-1), reduction="none"
                    )
                    loss = loss + cfg.aux_weight * (ce * mc.reshape(-1)).sum() / n_valid
                optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
                optimizer.step()
                total += loss.item() * n_valid
                count += int(n_valid)
        mean_loss = total / max(count, 1)
    net.eval()
    return mean_loss


# ------------------------------------------------------------------------------ the run


def validation_maps(cfg: SensorsConfig) -> list[tuple[str, Workspace]]:
    """The validation maps: ``cfg.validation_maps`` per family, seeds from
    :data:`VALIDATION_MAP_SEED`."""
    return [
        (f, family_map(f, VALIDATION_MAP_SEED + k))
        for f in cfg.families
        for k in range(cfg.validation_maps)
    ]


def validate(net: Any, maps: list[tuple[str, Workspace]], seed: int) -> dict[str, Any]:
    """The student alone on every validation map, one trial each: success rate, steps."""
    student = StudentActor(net)
    rng = np.random.default_rng([seed, 0xA11D])
    ok: dict[str, list[bool]] = {}
    steps = 0
    for fam, ws in maps:
        env = make_map_env(ws)
        ep = run_episode(env, student, 0.0, rng, 10**9, label=False, family=fam)
        ok.setdefault(fam, []).append(ep.success)
        steps += len(ep.obs)
        env.close()
    all_ok = [s for v in ok.values() for s in v]
    return {
        "success": float(np.mean(all_ok)),
        "by_family": {f: float(np.mean(v)) for f, v in ok.items()},
        "steps": steps,
    }


def _save_episodes(path: Path, episodes: list[Episode]) -> None:
    lengths = np.array([len(e.obs) for e in episodes], np.int64)
    np.savez_compressed(
        path,
        lengths=lengths,
        obs=np.concatenate([e.obs for e in episodes]),
        action=np.concatenate([e.action for e in episodes]),
        aux=np.concatenate([e.aux for e in episodes]),
        success=np.array([e.success for e in episodes]),
        family=np.array([e.family for e in episodes]),
        expert_steps=np.array([e.expert_steps for e in episodes], np.int64),
    )


def _load_episodes(path: Path) -> list[Episode]:
    with np.load(path) as npz:
        z = {k: npz[k] for k in npz.files}  # each access of an .npz decompresses: once
    bounds = np.concatenate([[0], np.cumsum(z["lengths"])])
    return [
        Episode(
            z["obs"][a:b],
            z["action"][a:b],
            z["aux"][a:b],
            bool(z["success"][k]),
            str(z["family"][k]),
            int(z["expert_steps"][k]),
        )
        for k, (a, b) in enumerate(itertools.pairwise(bounds))
    ]


def save_model(net: Any, out: Path) -> None:
    """``model.pt`` (``state_dict``) and ``architecture.json`` into ``out``."""
    import torch

    from hvff_gym.policies.learned import ARCHITECTURE_FILE, WEIGHTS_FILE

    out.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), out / WEIGHTS_FILE)
    (out / ARCHITECTURE_FILE).write_text(json.dumps(net.arch.to_dict(), indent=2) + "\n")


def run_sensors_dagger(
    cfg: SensorsConfig,
    out: str | Path,
    command: str = "",
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run (or resume) DAgger over sequences into ``out``; returns the run record.

    ``out`` receives ``data/round_NN.npz`` (each round's labelled episodes), ``round_NN/``
    (the student after each round), ``best/`` (the best on validation so far),
    ``progress.csv`` and ``run.json`` (config, rows, best round, wall time, env steps).
    A run found in ``out`` resumes after its last finished round.
    """
    import torch

    from hvff_gym.policies.learned import ARCHITECTURE_FILE, WEIGHTS_FILE
    from hvff_gym.policies.recurrent_net import RecurrentArch, build_net

    torch.set_num_threads(1)
    out = Path(out)
    (out / "data").mkdir(parents=True, exist_ok=True)
    run_path = out / RUN_FILE
    record: dict[str, Any]
    if run_path.is_file():
        record = json.loads(run_path.read_text())
        given = json.loads(json.dumps(asdict(cfg)))
        differ = sorted(
            k for k in given if k not in RESUMABLE and record["config"].get(k) != given[k]
        )
        if differ:
            raise ValueError(
                f"{run_path}: the run in {out} has another config ({', '.join(differ)} "
                f"differ); resume with the same settings (only {', '.join(RESUMABLE)} may "
                f"change) or use a new --out"
            )
        record["config"] = given
        record.setdefault("commands", [record["command"]]).append(command)
        log(f"resuming after round {len(record['rows']) - 1}")
    else:
        record = {
            "config": asdict(cfg),
            "command": command,
            "expert": "tangent-bug (hvff_gym.policies.bug.tangent_bug.TangentBugPolicy)",
            "seeds": {
                "train_map_seed": TRAIN_MAP_SEED,
                "validation_map_seed": VALIDATION_MAP_SEED,
            },
            "python": sys.version.split()[0],
            "torch": torch.__version__,
            "platform": platform.platform(),
            "rows": [],
            "best_round": None,
            "wall_time_s": 0.0,
            "env_steps": 0,
            "labelled_steps": 0,
        }
    if cfg.init_from is not None and not record["rows"]:
        _start_from(Path(cfg.init_from), out, record, log)
    torch.manual_seed(cfg.seed)
    obs_dim = int(make_map_env(family_map("procedural", TRAIN_MAP_SEED)).observation_space.shape[0])
    arch = RecurrentArch(obs_dim, cfg.embed_dim, cfg.hidden_dim, cfg.head_dim)
    net = build_net(arch)
    optimizer = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate)
    start_round = len(record["rows"])
    if start_round > 0:
        last = out / f"round_{start_round - 1:02d}"
        net.load_state_dict(torch.load(last / WEIGHTS_FILE, weights_only=True))
        if (last / "optimizer.pt").is_file():
            optimizer.load_state_dict(torch.load(last / "optimizer.pt", weights_only=True))
            for group in optimizer.param_groups:  # the config's (a run started from another)
                group["lr"] = cfg.learning_rate
        assert (last / ARCHITECTURE_FILE).is_file()
    episodes: list[Episode] = []
    for r in range(start_round):
        episodes += _load_episodes(out / "data" / f"round_{r:02d}.npz")
    vmaps = validation_maps(cfg)
    fams = list(cfg.families)
    weights = np.array([cfg.families[f] for f in fams], float)
    weights /= weights.sum()
    t_start = time.monotonic() - float(record["wall_time_s"])
    map_counter = int(record.get("maps_drawn", 0))
    for r in range(start_round, cfg.rounds):
        elapsed = time.monotonic() - t_start
        if cfg.time_budget_s is not None and r > 0 and elapsed > cfg.time_budget_s:
            log(f"time budget reached after round {r - 1} ({elapsed:.0f} s)")
            break
        rng = np.random.default_rng([cfg.seed, r])
        beta = cfg.beta(r)
        n_eps = cfg.episodes_round0 if r == 0 else cfg.episodes_per_round
        student = None if r == 0 else StudentActor(net)
        t0 = time.monotonic()
        new: list[Episode] = []
        env_steps = 0
        for _ in range(n_eps):
            fam = fams[int(rng.choice(len(fams), p=weights))]
            ws = family_map(fam, TRAIN_MAP_SEED + map_counter)
            map_counter += 1
            env = make_map_env(ws, cfg.max_episode_steps)
            ep = run_episode(
                env,
                student,
                beta,
                rng,
                cfg.segment_steps,
                family=fam,
                takeover_range_m=cfg.takeover_range_m,
            )
            env.close()
            new.append(ep)
            env_steps += len(ep.obs)
        collect_s = time.monotonic() - t0
        _save_episodes(out / "data" / f"round_{r:02d}.npz", new)
        episodes += new
        t1 = time.monotonic()
        loss = fit(net, optimizer, episodes, cfg, rng, cfg.epochs_per_round)
        fit_s = time.monotonic() - t1
        t2 = time.monotonic()
        val = validate(net, vmaps, cfg.seed)
        val_s = time.monotonic() - t2
        rdir = out / f"round_{r:02d}"
        save_model(net, rdir)
        torch.save(optimizer.state_dict(), rdir / "optimizer.pt")
        record["env_steps"] += env_steps + val["steps"]
        record["labelled_steps"] += env_steps
        row = {
            "round": r,
            "beta": beta,
            "episodes": n_eps,
            "dataset_steps": int(sum(len(e.obs) for e in episodes)),
            "driven_success": float(np.mean([e.success for e in new])),
            "student_share": float(1 - sum(e.expert_steps for e in new) / max(env_steps, 1)),
            "loss": loss,
            "val_success": val["success"],
            "val_by_family": val["by_family"],
            "collect_s": round(collect_s, 1),
            "fit_s": round(fit_s, 1),
            "val_s": round(val_s, 1),
            "run": str(out),
        }
        record["rows"].append(row)
        best = record["best_round"]
        if best is None or val["success"] >= record["rows"][best]["val_success"]:
            record["best_round"] = r
            save_model(net, out / "best")
        record["maps_drawn"] = map_counter
        record["wall_time_s"] = time.monotonic() - t_start
        run_path.write_text(json.dumps(record, indent=2) + "\n")
        _write_progress(out / PROGRESS_FILE, record["rows"])
        log(
            f"round {r}: beta {beta:.2f}, {env_steps} steps, driven success "
            f"{row['driven_success']:.2f}, loss {loss:.4f}, val {val['success']:.3f} "
            f"{val['by_family']}, collect {collect_s:.0f} s, fit {fit_s:.0f} s, "
            f"val {val_s:.0f} s, best round {record['best_round']}"
        )
    return record


def _start_from(src: Path, out: Path, record: dict[str, Any], log: Callable[[str], None]) -> None:
    """Copy ``src``'s finished rounds into ``out`` as this run's first rounds."""
    import shutil

    init = json.loads((src / RUN_FILE).read_text())
    rows = init["rows"]
    if not rows:
        raise ValueError(f"init_from: the run in {src} has no finished round")
    for r in range(len(rows)):
        shutil.copy2(src / "data" / f"round_{r:02d}.npz", out / "data" / f"round_{r:02d}.npz")
    last = f"round_{len(rows) - 1:02d}"
    shutil.copytree(src / last, out / last, dirs_exist_ok=True)
    best = int(init["best_round"])
    shutil.copytree(src / f"round_{best:02d}", out / "best", dirs_exist_ok=True)
    record["init"] = {k: init[k] for k in ("config", "command", "rows", "best_round")}
    record["rows"] = [{**row, "run": str(src)} for row in rows]
    record["best_round"] = best
    for key in ("wall_time_s", "env_steps", "labelled_steps", "maps_drawn"):
        record[key] = init.get(key, 0)
    log(f"starting from {src}'s {len(rows)} rounds (best round {best})")


def _write_progress(path: Path, rows: list[dict[str, Any]]) -> None:
    keys = [k for k in rows[-1] if k not in ("val_by_family", "run")]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for row in rows:
            w.writerow([row[k] for k in keys])


def main(argv: list[str] | None = None) -> int:
    """``python -m baselines.imitation.sensors --out runs/il-sensors/NAME [options]``."""
    import argparse
    import shlex

    p = argparse.ArgumentParser(
        prog="python -m baselines.imitation.sensors", description=__doc__.split("\n")[0]
    )
    p.add_argument("--out", required=True)
    p.add_argument("--rounds", type=int, default=SensorsConfig.rounds)
    p.add_argument("--episodes-round0", type=int, default=SensorsConfig.episodes_round0)
    p.add_argument("--episodes-per-round", type=int, default=SensorsConfig.episodes_per_round)
    p.add_argument("--epochs-per-round", type=int, default=SensorsConfig.epochs_per_round)
    p.add_argument("--hidden-dim", type=int, default=SensorsConfig.hidden_dim)
    p.add_argument("--validation-maps", type=int, default=SensorsConfig.validation_maps)
    p.add_argument("--seed", type=int, default=SensorsConfig.seed)
    p.add_argument("--time-budget-s", type=float, default=None)
    p.add_argument("--takeover-range-m", type=float, default=None)
    p.add_argument("--init-from", default=None)
    p.add_argument("--beta0", type=float, default=SensorsConfig.beta0)
    p.add_argument("--learning-rate", type=float, default=SensorsConfig.learning_rate)
    a = p.parse_args(argv)
    cfg = SensorsConfig(
        rounds=a.rounds,
        episodes_round0=a.episodes_round0,
        episodes_per_round=a.episodes_per_round,
        epochs_per_round=a.epochs_per_round,
        hidden_dim=a.hidden_dim,
        validation_maps=a.validation_maps,
        seed=a.seed,
        time_budget_s=a.time_budget_s,
        takeover_range_m=a.takeover_range_m,
        init_from=a.init_from,
        beta0=a.beta0,
        learning_rate=a.learning_rate,
    )
    command = "python -m baselines.imitation.sensors " + shlex.join(
        sys.argv[1:] if argv is None else argv
    )
    run_sensors_dagger(cfg, a.out, command, log=lambda s: print(s, flush=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())

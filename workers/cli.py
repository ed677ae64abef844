"""The ``gafrl-train`` and ``gafrl-eval`` command lines.

Bad configurations are refused with a clear message before Ray starts.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from biped_marl.feedback import FEEDBACKS
from biped_marl.tasks import PRESETS

from biped_marl.workers.training.config import TrainConfig, train_config
from biped_marl.workers.training.options_cli import (KEEP_GOING_FLAG, OPTION_ALIASES,
                                                     STOP_FLAG, option_name)
from biped_marl.workers.training.recipes import OPTIONS, RECIPES, all_option_names
from biped_marl.workers.training.ranking import RANKINGS
from biped_marl.workers.training.robust_options import FLOORS, START_CHOICES
from biped_marl.agents.agent_types import SURFACES


CHOICES = {"feedback": FEEDBACKS, "disturbances": tuple(PRESETS), "protocol": tuple(OPTIONS),
           "recipe": tuple(r.key for r in RECIPES) + tuple(dict.fromkeys(r.name for r in RECIPES)),
           "ranking": tuple(RANKINGS), "fuzzy_surface": tuple(SURFACES),
           "start": START_CHOICES, "champion_floor": FLOORS}
"""The allowed values of the options that take a name, from their one home each."""


def field_docs(cls) -> dict[str, str]:
    """The docstring under each field of a dataclass (read from its source)."""
    import ast
    import inspect
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, following in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(following, ast.Expr) and \
                isinstance(following.value, ast.Constant) and isinstance(following.value.value,
                                                                         str):
            docs[node.target.id] = " ".join(following.value.value.split())
    return docs


def add_dataclass_options(parser: argparse.ArgumentParser, cls, switches: dict | None = None,
                          choices: dict | None = None, names: dict | None = None,
                          aliases: dict | None = None) -> None:
    """Every field of the dataclass ``cls`` becomes an option ``--field-name``, its type from
    the annotation (int, float, else str), its help text the field's docstring. ``switches``
    maps a boolean field to ``(flag, action)``: ``store_false`` for a field on by default,
    ``store_true`` for one off by default. ``choices`` restricts fields to listed values;
    ``names`` gives a field another option name; ``aliases`` adds older option names that
    still parse (recorded commands keep running after a rename)."""
    import dataclasses

    docs = field_docs(cls)
    switches, choices = switches or {}, choices or {}
    for f in dataclasses.fields(cls):
        help_text = docs[f.name].replace("%", "%%")
        if f.name in switches:
            flag, action = switches[f.name]
            if action == "store_false":
                help_text = "skip this (on by default): " + help_text
            parser.add_argument(flag, dest=f.name, action=action, default=f.default,
                                help=help_text)
            continue
        kind = str(f.type)
        convert = int if kind.startswith("int") else float if kind.startswith("float") else str
        flag = (names or {}).get(f.name, "--" + f.name.replace("_", "-"))
        parser.add_argument(flag, *(aliases or {}).get(f.name, ()), dest=f.name, type=convert,
                            default=f.default, choices=choices.get(f.name), help=help_text)


def _option_fields() -> list:
    """The recipe options as dataclass fields, each once (robust's, then paper's)."""
    import dataclasses

    seen, out = set(), []
    for cls in (OPTIONS["robust"], OPTIONS["paper"]):
        for f in dataclasses.fields(cls):
            if f.name not in seen:
                seen.add(f.name)
                out.append((cls, f))
    return out


def _train_parser() -> argparse.ArgumentParser:
    """The TrainConfig fields, then every recipe option (given ones become overrides)."""
    p = argparse.ArgumentParser(
        prog="gafrl-train", description="Train GA+TD (or FRL) balance agents on the biped. "
        "Recipes: " + "; ".join(f"{r.key}: {r.summary}" for r in RECIPES) + ".")
    config = p.add_argument_group("run")
    for f in dataclasses.fields(TrainConfig):
        if f.name == "overrides":
            continue
        _add_field(config, TrainConfig, f, f.default)
    config.add_argument("--protocol", choices=CHOICES["protocol"], default=None,
                        help="the protocol's default recipe (recipe robust or paper)")
    recipe = p.add_argument_group("recipe options (each given one overrides the recipe's)")
    for cls, f in _option_fields():
        if f.name == "stop_on_success":
            recipe.add_argument(STOP_FLAG, dest=f.name, action="store_const", const=True,
                                default=None, help="stop at the first successful generation")
            recipe.add_argument(KEEP_GOING_FLAG, dest=f.name, action="store_const",
                                const=False, default=None,
                                help="train for the whole budget after a success")
            continue
        _add_field(recipe, cls, f, None)
    p.add_argument("--resume", action="store_true",
                   help="continue the run checkpointed in --out (same options)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run that --out already holds")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--size-for-workers", type=int, default=None, metavar="N",
                   help="robust: set --population and --scenarios for a pool of N workers "
                        "(workers.pool.scaling; the config records the numbers)")
    return p


def _add_field(group, cls, f, default) -> None:
    """One option of a dataclass field: its type from the annotation, its help its doc."""
    kind = str(f.type)
    convert = int if kind.startswith("int") else float if kind.startswith("float") else str
    help_text = field_docs(cls)[f.name].replace("%", "%%")
    group.add_argument(option_name(f.name), *OPTION_ALIASES.get(f.name, ()), dest=f.name,
                       type=convert, default=default, choices=CHOICES.get(f.name),
                       help=help_text)


def parse_train_args(argv: list[str] | None = None) -> tuple[TrainConfig, bool, bool]:
    """Parse and validate; exits with status 2 and a clear message on a bad config."""
    config, resume, quiet, _ = _parse_train_args(argv)
    return config, resume, quiet


def _parse_train_args(argv):
    from biped_marl.workers.training.run_folder import RunFolder

    parser = _train_parser()
    ns = parser.parse_args(argv)
    values = {k: v for k, v in vars(ns).items()
              if k not in ("resume", "quiet", "overwrite", "size_for_workers")}
    options = set(all_option_names())
    values = {k: v for k, v in values.items() if not (k in options and v is None)}
    if values.get("protocol") is None:
        values.pop("protocol", None)
    try:
        if ns.size_for_workers is not None:
            values.update(_sized(ns, parser))
        config = train_config(**values)
        RunFolder.check_path(config.out)
        if config.address:
            from biped_marl.workers.pool.ray_pool import check_address
            check_address(config.address)
    except ValueError as exc:
        parser.error(str(exc))
    if ns.resume and ns.overwrite:
        parser.error("--resume and --overwrite contradict each other; choose one")
    return config, ns.resume, ns.quiet, ns.overwrite


def _sized(ns, parser) -> dict:
    """--size-for-workers: the population and scenarios it sets (workers.pool.scaling)."""
    from biped_marl.workers.pool.scaling import sized_for

    if ns.population is not None or ns.scenarios is not None:
        parser.error("--size-for-workers sets --population and --scenarios; give either it "
                     "or them")
    if ns.protocol == "paper" or (ns.recipe or "").startswith("paper"):
        parser.error("--size-for-workers sizes the robust protocol; paper keeps §5.1's sizes")
    population, scenarios = sized_for(ns.size_for_workers)
    return {"population": population, "scenarios": scenarios}


def train_main(argv: list[str] | None = None) -> dict:
    """Run ``gafrl-train`` with ``argv``; return the run's summary."""
    from biped_marl.workers.pool.ray_pool import WorkerPool
    from biped_marl.workers.training.trainer import Trainer

    import sys

    from biped_marl.workers.training.run_folder import RunFolder, RunFolderError

    config, resume, quiet, overwrite = _parse_train_args(argv)
    folder = RunFolder(config.out)
    try:  # before Ray starts: a refused folder costs nothing and writes nothing
        saved = folder.open(config.result_affecting(), resume, overwrite)
    except RunFolderError as exc:
        print(f"gafrl-train: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    try:
        with WorkerPool(config.env_config_dict(), workers=config.pool_workers(),
                        address=config.address) as pool:
            summary = Trainer(config, pool, progress=not quiet).run(folder=folder,
                                                                   saved=saved)
    finally:
        folder.close()
    print(json.dumps(summary, indent=2))
    return summary


def eval_main(argv: list[str] | None = None) -> list[dict]:
    """Replay a trained policy (or the untrained expert) on N seeds; return one row each."""
    from biped_marl.env import BipedWalkEnv

    from biped_marl.workers.evaluation import artifacts, quality
    from biped_marl.workers.pool.envs import env_config_from_dict
    from biped_marl.env import AGENTS

    from biped_marl.workers.evaluation.recording import walk_frames, write_gif
    from biped_marl.workers.evaluation.rollouts import rollout
    from biped_marl.workers.evaluation.seeds import held_out_seeds

    p = argparse.ArgumentParser(prog="gafrl-eval", description=eval_main.__doc__)
    p.add_argument("--policy", required=True,
                   help="a run directory, 'expert' (Table 3), 'linear' (the law (3, 1)) or "
                        "'linear:K1,K2'")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--run-seed", type=int, default=0)
    p.add_argument("--max-walk-time-s", type=float, default=120.0)
    p.add_argument("--record", default=None, help="write a GIF of the first seed")
    p.add_argument("--record-seconds", type=float, default=10.0,
                   help="length of the recorded GIF (s)")
    p.add_argument("--out", default=None,
                   help="where to save ZMP traces (default: results/eval/<policy folder name>)")
    ns = p.parse_args(argv)
    if ns.seeds < 1:
        p.error(f"--seeds must be >= 1, got {ns.seeds}")
    policy, out = _eval_policy_and_out(p, ns)
    out.mkdir(parents=True, exist_ok=True)
    env_dict = dict(policy["env"])
    env_dict["max_walk_time_s"] = ns.max_walk_time_s
    env_config = env_config_from_dict(env_dict)
    rows = []
    for k, seed in enumerate(held_out_seeds(ns.run_seed, ns.seeds)):
        render = "rgb_array" if ns.record and k == 0 else None
        env = BipedWalkEnv(env_config, render_mode=render)
        if render:
            frames = walk_frames(env, policy, seed, min(ns.record_seconds, ns.max_walk_time_s))
            write_gif(frames, Path(ns.record), fps=15)
        genomes = {a: np.asarray(policy["agents"][a]["genome"]) for a in AGENTS}
        r = rollout(env, policy["actor_kind"], genomes, policy["critics"], seed,
                    ns.max_walk_time_s, index=k, record=True)
        env.close()
        artifacts.write_trace(out / f"eval_zmp_seed{k}.csv", r.trace)
        rows.append({"seed": seed, "walk_time_s": r.walk_time_s, "distance_m": r.distance_m,
                     "success": r.success, "fell": r.fell, "steps": r.steps, **r.quality})
        print(f"seed {seed}: walked {r.walk_time_s:6.1f} s, {r.distance_m:5.2f} m, "
              f"success={r.success}, chatter {r.quality['chatter_x_share']:.2f} / "
              f"{r.quality['chatter_y_share']:.2f}")
    artifacts.write_table(out / "eval.csv", rows)
    pooled = quality.pooled(rows)
    print(f"success {sum(r['success'] for r in rows)}/{len(rows)}; chatter x / y "
          f"{pooled['chatter_x_share']:.3f} / {pooled['chatter_y_share']:.3f}, RMS ZMP error "
          f"{100 * pooled['zmp_rms_x_m']:.2f} / {100 * pooled['zmp_rms_y_m']:.2f} cm, Sm "
          f"{pooled['smoothness_x_hz']:.1f} / {pooled['smoothness_y_hz']:.1f} Hz; traces in "
          f"{out}")
    return rows


def _eval_policy_and_out(p: argparse.ArgumentParser, ns: argparse.Namespace
                         ) -> tuple[dict, Path]:
    """gafrl-eval's policy (a reference by name, or a run folder's policy.json) and where its
    traces go; a parser error naming the bad argument otherwise."""
    from biped_marl.workers.evaluation.controllers import controller_policy, load_policy

    if ns.policy == "expert" or ns.policy == "linear" or ns.policy.startswith("linear:"):
        try:
            _, policy = controller_policy(ns.policy, TrainConfig(agent_type="gafrl-b")
                                          .env_config_dict())
        except ValueError as exc:
            p.error(str(exc))
        return policy, Path(ns.out or
                            f"results/{ns.policy.replace(':', '_').replace(',', '_')}_eval")
    path = Path(ns.policy) / "policy.json"
    if not path.is_file():
        p.error(f"--policy {ns.policy!r} has no policy.json")
    try:
        policy = load_policy(path)
    except ValueError as exc:
        p.error(str(exc))
    out = Path(ns.out or Path("results") / "eval" / Path(ns.policy).resolve().name)
    if out.resolve() == Path(ns.policy).resolve():
        p.error("--out must not be the --policy folder that is read")
    return policy, out


def train_cli() -> int:
    """Console entry point of ``gafrl-train``: exit 0 when done, 2 on a bad config, 130 on
    Ctrl-C (after Ray has been shut down; the last checkpoint resumes with --resume)."""
    import sys

    from biped_marl.workers.pool.task_streams import defer_interrupts

    defer_interrupts()
    try:
        train_main()
    except KeyboardInterrupt:
        print("gafrl-train: interrupted; the last finished generation is checkpointed, "
              "continue with --resume", file=sys.stderr)
        sys.exit(130)
    return 0


def eval_cli() -> int:
    """Console entry point of ``gafrl-eval`` (exit status 0)."""
    eval_main()
    return 0


def options_markdown() -> str:
    """Every ``gafrl-train`` option as a Markdown table, and the recipes' values of the
    options (docs/training.md embeds it; a test checks that the page carries this one)."""
    docs = field_docs(TrainConfig)
    rows = ["| option | default | meaning |", "|---|---|---|"]
    for f in dataclasses.fields(TrainConfig):
        if f.name == "overrides":
            continue
        default = "see meaning" if f.default is None else f"`{f.default}`"
        rows.append(_md_row(option_name(f.name), default, docs[f.name], CHOICES.get(f.name)))
    rows += ["", "| recipe option | " + " | ".join(f"`{r.key}`" for r in RECIPES)
             + " | meaning |", "|---|" + "---|" * len(RECIPES) + "---|"]
    for cls, f in _option_fields():
        flag = STOP_FLAG if f.name == "stop_on_success" else option_name(f.name)
        values = [f"`{getattr(r.options, f.name)}`" if hasattr(r.options, f.name) else "–"
                  for r in RECIPES]
        text = field_docs(cls)[f.name].replace("|", "\\|")
        if f.name in CHOICES:
            text += " Choices: " + ", ".join(f"`{c}`" for c in CHOICES[f.name]) + "."
        rows.append(f"| `{flag}` | " + " | ".join(values) + f" | {text} |")
    return "\n".join(rows) + "\n"


def _md_row(flag: str, default: str, text: str, choices) -> str:
    text = text.replace("|", "\\|")
    if choices:
        text += " Choices: " + ", ".join(f"`{c}`" for c in choices) + "."
    return f"| `{flag}` | {default} | {text} |"


def reproduce_cli(argv: list[str] | None = None) -> int:
    """Console entry point of ``gafrl-reproduce`` (``workers.reporting.reproduce``)."""
    from biped_marl.workers.reporting.reproduce import FLAGS, ReproduceArgs, plan, run_all
    from biped_marl.workers.reporting import reproduce

    d = ReproduceArgs()
    p = argparse.ArgumentParser(prog="gafrl-reproduce", description=reproduce.__doc__.splitlines()[0])
    add_dataclass_options(p, ReproduceArgs, {
        name: (flag, "store_true" if name in ("report_only", "quick") else "store_false")
        for name, flag in FLAGS.items()})
    p.add_argument("--resume", action="store_true",
                   help="(kept for old scripts) checkpointed runs are always resumed")
    ns = p.parse_args(argv)
    values = {k: v for k, v in vars(ns).items() if k != "resume"}
    args = replace(d, **values)
    if args.quick:
        out = Path(args.out if args.out != d.out else "results/quick")
        from biped_marl.workers.reporting.quick import QUICK, run_quick
        from biped_marl.workers.training.run_folder import RunFolderError
        try:
            TrainConfig(**QUICK, workers=args.workers, out=str(out))
            run_quick(out, args.workers)
        except (ValueError, RunFolderError) as exc:
            p.error(str(exc))
        return 0
    try:  # validate every run before any Ray start
        plan(args)
    except ValueError as exc:
        p.error(str(exc))
    from biped_marl.workers.training.run_folder import RunFolderError
    try:
        run_all(args)
    except RunFolderError as exc:
        p.error(str(exc))
    return 0


"""The RL clients as a user meets them: every snippet of ``docs/clients.md`` (and the README's one)
saved as a script and run (small budgets), SB3's evaluation on ``MazeVecEnv``, the rl-zoo3
helpers shipped in the package."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "clients.md"
SMALL = {
    ".learn(100_000": ".learn(128",
    "n_steps=2048": "n_steps=64",
    "n_steps=512": "n_steps=32",
    "n_steps=128": "n_steps=8",
    "batch_size=128": "batch_size=64",
    "eval_freq=2_048": "eval_freq=16",
    "n_eval_episodes=8": "n_eval_episodes=2",
    'observation="cells")': 'observation="cells", max_episode_steps=50)',  # MazeVecEnv's
    "video_length=300": "video_length=3",
    "range(301)": "range(4)",
    "range(1_000)": "range(50)",
    "range(100)": "range(10)",
}
"""The snippets' budgets, made small for a test (a snippet's text, its test's text)."""
STARTS_PROCESSES = ("SubprocVecEnv", 'vectorization_mode="async"', "AsyncVectorEnv")
GUARD = 'if __name__ == "__main__":'
MONITOR_WARNING = "Evaluation environment is not wrapped"
"""The start of SB3's warning that ``evaluate_policy`` sees no ``Monitor``: an error here."""


def code_blocks(path: Path, lang: str) -> list[tuple[str, str]]:
    """(section, code) of each ``lang`` block of the Markdown file ``path``, in order; the
    section is the slug of the last ``##`` heading above it."""
    out, section = [], "top"
    for part in re.split(r"(^## [^\n]*$|^```\w*\n.*?^```$)", path.read_text(), flags=re.M | re.S):
        if part.startswith("## "):
            section = re.sub(r"[^a-z0-9]+", "-", part[3:].lower()).strip("-")
        elif part.startswith(f"```{lang}\n"):
            out.append((section, part[len(lang) + 4 : -3]))
    return out


def _snippets() -> list:
    params, seen = [], {}
    for section, code in code_blocks(DOC, "python"):
        seen[section] = seen.get(section, 0) + 1
        slow = "SubprocVecEnv" in code  # each forkserver worker imports the package and torch
        marks = [pytest.mark.slow] if slow else []
        params.append(pytest.param(code, id=f"{section}-{seen[section]}", marks=marks))
    return params


def _needs(code: str) -> list[str]:
    """The modules a snippet imports at its top (and moviepy for a video)."""
    names = {"moviepy"} if "VecVideoRecorder" in code else set()
    for node in ast.parse(code).body:
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return sorted(names)


def run_script(code: str, folder: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """Save ``code`` in ``folder`` and run it there as a script, as a user would; SB3's missing
    ``Monitor`` warning is an error."""
    script = folder / "snippet.py"
    script.write_text(code)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-W", f"error:{MONITOR_WARNING}", str(script)]
    return subprocess.run(cmd, cwd=folder, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("code", _snippets())
def test_every_snippet_of_the_clients_page_runs_as_a_saved_script(
    code: str, tmp_path: Path
) -> None:
    """A snippet that starts processes has the ``__main__`` guard (without it, a saved script's
    workers fail "before the current process has finished its bootstrapping phase"), and each
    snippet runs as a script with its budget made small."""
    if any(s in code for s in STARTS_PROCESSES):
        assert GUARD in code, "a snippet that starts processes needs the __main__ guard"
    if "SubprocVecEnv" in code:
        assert 'os.environ.setdefault("OMP_NUM_THREADS", "1")' in code
    for name in _needs(code):
        if importlib.util.find_spec(name) is None:
            pytest.skip(f"{name} is not installed")
    small = code
    for big, little in SMALL.items():
        small = small.replace(big, little)
    out = run_script(small, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    if "VecVideoRecorder" in code:
        assert list((tmp_path / "videos").glob("*.mp4"))


def test_the_readme_keeps_one_snippet_the_clients_page_has() -> None:
    """The README shows the single-env snippet (run above as the page's first) and points to
    ``docs/clients.md`` for the rest."""
    readme = ROOT / "README.md"
    blocks = [code for _, code in code_blocks(readme, "python")]
    assert len(blocks) == 1 and "gym.make(" in blocks[0]
    assert blocks[0] == code_blocks(DOC, "python")[0][1]
    assert "(docs/clients.md)" in readme.read_text()


def test_sb3_evaluation_counts_the_vec_envs_episodes_as_a_monitor_would() -> None:
    """``evaluate_policy`` and ``EvalCallback`` see ``MazeVecEnv``'s own ``info["episode"]`` as a
    ``Monitor``'s: no warning, and the episodes a ``Monitor``-wrapped ``DummyVecEnv`` of
    ``MazeEnv``s gives (same seeds, same policy)."""
    import warnings

    from gymnasium.wrappers import TimeLimit
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from neatnc_mj.envs import MazeEnv
    from neatnc_mj.envs.vec_env import MazeVecEnv

    steps = 40  # short episodes: the policy is untrained
    venv = MazeVecEnv("dynamic", 2, max_episode_steps=steps)
    singles = DummyVecEnv([lambda: Monitor(TimeLimit(MazeEnv("dynamic"), steps))] * 2)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluating = MazeVecEnv("dynamic", 2, max_episode_steps=steps)
        model.learn(64, callback=EvalCallback(evaluating, n_eval_episodes=2, eval_freq=32))
        results = []
        for env in (venv, singles):
            env.seed(5)
            results.append(
                evaluate_policy(model, env, n_eval_episodes=4, return_episode_rewards=True)
            )
    (r_vec, l_vec), (r_one, l_one) = results
    assert l_vec == l_one and len(l_vec) == 4
    assert r_vec == pytest.approx(r_one, abs=1e-6)  # Monitor rounds to 6 decimals
    assert venv.env_is_wrapped(Monitor) == [True, True]
    assert venv.env_is_wrapped(TimeLimit) == [False, False]


def test_the_rl_zoo3_helpers_are_part_of_the_package(capsys: pytest.CaptureFixture) -> None:
    """``neatnc_mj.envs.zoo`` ships the hyperparameters (package data, one entry per paper id) and
    adds them to PPO's ``train`` unless given others; rl-zoo3's ``logs/`` is git-ignored."""
    import neatnc_mj
    from neatnc_mj.envs import ENV_IDS
    from neatnc_mj.envs.zoo import HYPERPARAMS, main, zoo_args

    assert HYPERPARAMS.is_file()
    assert HYPERPARAMS.parent.parent.parent == Path(neatnc_mj.__file__).parent
    conf = ["--conf-file", str(HYPERPARAMS)]
    train = ["--algo", "ppo", "--env", "NeatNC/SMaze-v0"]
    assert zoo_args("train", train) == [*train, *conf]
    assert zoo_args("train", ["--env", "NeatNC/SMaze-v0"])[-2:] == conf  # ppo: rl-zoo3's default
    assert zoo_args("train", [*train, "-conf", "mine.yml"]) == [*train, "-conf", "mine.yml"]
    assert zoo_args("train", ["--algo=sac"]) == ["--algo=sac"]  # the shipped file is PPO's
    assert zoo_args("enjoy", train) == train
    with pytest.raises(ValueError, match="unknown rl-zoo3 tool 'plot'"):
        zoo_args("plot", [])
    assert main(["hyperparams"]) == 0 and capsys.readouterr().out.strip() == str(HYPERPARAMS)
    assert main([]) == 2 and main(["plot"]) == 2
    assert "/logs/" in (ROOT / ".gitignore").read_text().split()
    yaml = pytest.importorskip("yaml")
    table = yaml.safe_load(HYPERPARAMS.read_text())
    assert set(table) == set(ENV_IDS) and table["NeatNC/SMaze-v0"]["gamma"] == 1.0


def test_the_zoo_says_when_rl_zoo3_is_missing(monkeypatch, capsys) -> None:  # noqa: ANN001
    from neatnc_mj.envs.zoo import main

    monkeypatch.setitem(sys.modules, "rl_zoo3", None)  # importing it raises ImportError
    assert main(["train", "--env", "NeatNC/SMaze-v0"]) == 2
    assert "rl-zoo3 is not installed" in capsys.readouterr().err


@pytest.mark.slow  # trains, replays and records: three rl-zoo3 runs
def test_the_rl_zoo3_commands_of_the_clients_page_run(tmp_path: Path) -> None:
    """The page's rl-zoo3 commands (``python -m neatnc_mj.envs.zoo``) train, replay and record, run
    as written with tiny budgets; then rl-zoo3's own ``train`` with ``--gym-packages``."""
    for name in ("rl_zoo3", "moviepy"):
        if importlib.util.find_spec(name) is None:
            pytest.skip(f"{name} is not installed")
    [(_, block)] = code_blocks(DOC, "bash")
    small = {
        "--seed 0": "--seed 0 -n 128 --hyperparams n_envs:2 n_steps:64 batch_size:64",
        "-n 1000": "-n 20",
    }
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    for line in block.replace("\\\n", " ").splitlines():
        cmd = line.split("#")[0].replace("python -m", f"{sys.executable} -m", 1)
        for big, little in small.items():
            cmd = cmd.replace(big, little)
        out = subprocess.run(
            cmd, shell=True, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
        )
        assert out.returncode == 0, f"{cmd}\n{out.stderr[-3000:]}"
    assert list((tmp_path / "logs" / "ppo" / "NeatNC-SMaze-v0_1" / "videos").glob("*.mp4"))
    own = (
        f"{sys.executable} -m rl_zoo3.train --algo ppo --env NeatNC/Dynamic-v0 --gym-packages "
        f'neatnc_mj --conf-file "$({sys.executable} -m neatnc_mj.envs.zoo hyperparams)" -f logs '
        "-n 64 --hyperparams n_envs:2 n_steps:32 batch_size:64 --vec-env subproc"
    )
    out = subprocess.run(
        own, shell=True, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "logs" / "ppo" / "NeatNC-Dynamic-v0_1" / "NeatNC-Dynamic-v0.zip").exists()

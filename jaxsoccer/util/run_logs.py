"""What a training run logs as it goes: the metrics rows of every chunk, ``metrics.csv`` (written
atomically, read back on resume), the learning-curve figure and TensorBoard scalars."""

from __future__ import annotations

import csv
import io
import os
from typing import Dict, List, Optional

import numpy as np

from jaxsoccer.util import checkpoint


def metric_rows(m: Dict[str, np.ndarray], chunk: int, points: List[Dict], wall: float) -> List[Dict]:
    """One row per (grid point, seed) of a chunk's metrics ``m`` (leaves ``(P, S)``)."""
    rows = []
    n_points, n_seeds = np.asarray(m["env_steps"]).shape[:2]
    for p in range(n_points):
        for s in range(n_seeds):
            row = {"point": p, "seed": s, "chunk": chunk, "wall_time": round(wall, 3)}
            for k, v in points[p].items():
                row[f"hp:{k}"] = v
            for k, v in m.items():
                x = np.asarray(v)[p, s]
                row[k] = x.item()
            rows.append(row)
    return rows


def write_metrics_csv(path: str, rows: List[Dict]) -> None:
    """All rows so far, written whole and atomically (a crash leaves the previous file)."""
    if not rows:
        return
    cols = list(rows[0].keys())
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    checkpoint.atomic_write_text(path, buf.getvalue())


def read_metrics_csv(path: str, before_chunk: int, rows_per_chunk: int = None) -> List[Dict]:
    """The rows of chunks ``< before_chunk``. With ``rows_per_chunk`` (grid points x seeds) every one
    of those chunks must be there in full, else a ValueError says which are missing: a resumed
    run never silently loses part of its history."""
    if not os.path.isfile(path):
        if rows_per_chunk and before_chunk > 0:
            raise ValueError(f"cannot resume: {path} is missing but the checkpoint is at chunk {before_chunk}; restore it, or start over with --force")
        return []
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        out = [{k: _num(v) for k, v in r.items()} for r in rows if int(r["chunk"]) < before_chunk]
    except (ValueError, TypeError, KeyError, csv.Error) as e:
        raise ValueError(f"cannot resume: {path} is damaged ({type(e).__name__}: {e}); restore it, or start over with --force") from None
    if rows_per_chunk:
        counts = {}
        for r in out:
            counts[int(r["chunk"])] = counts.get(int(r["chunk"]), 0) + 1
        missing = [c for c in range(before_chunk) if counts.get(c, 0) != rows_per_chunk]
        if missing:
            raise ValueError(
                f"cannot resume: {path} lacks the rows of chunk(s) {', '.join(map(str, missing))} (the checkpoint is at chunk {before_chunk}); "
                "restore the file, or start over with --force"
            )
    return out


def _num(v: str):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return v
    return int(f) if f.is_integer() and "." not in v and "e" not in v.lower() and "nan" not in v.lower() else f


def plot_learning_curve(path: str, rows: List[Dict], points: List[Dict], title: str) -> None:
    """Goal rate and episode return against env steps (mean over seeds, min-max band)."""
    import matplotlib  # lazy: pyplot needs its Agg backend chosen first, and only this function plots

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for p in range(len(points)):
        sub = [r for r in rows if int(r["point"]) == p]
        seeds = sorted({int(r["seed"]) for r in sub})
        chunks = sorted({int(r["chunk"]) for r in sub})
        label = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in points[p].items()) or None
        for ax, key in zip(axes, ("goal_rate", "episode_return")):
            grid = np.full((len(seeds), len(chunks)), np.nan)
            steps = np.zeros(len(chunks))
            for r in sub:
                i, j = seeds.index(int(r["seed"])), chunks.index(int(r["chunk"]))
                grid[i, j] = float(r[key])
                steps[j] = float(r["env_steps"])
            with np.errstate(all="ignore"):
                import warnings

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    mean, lo, hi = np.nanmean(grid, 0), np.nanmin(grid, 0), np.nanmax(grid, 0)
            (line,) = ax.plot(steps, mean, label=label)
            if len(seeds) > 1:
                ax.fill_between(steps, lo, hi, alpha=0.2, color=line.get_color())
            ax.set_xlabel("env steps per seed")
            ax.set_ylabel(key.replace("_", " "))
    axes[0].set_ylim(-0.02, 1.02)
    if len(points) > 1:
        axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    checkpoint.atomic_write_bytes(path, buf.getvalue())


class TensorBoardLog:
    """The metrics rows as TensorBoard scalars (one event folder per grid point and seed, so that
    TensorBoard overlays the seeds); a no-op when ``tensorboardX`` is not installed."""

    SKIP = ("point", "seed", "chunk", "env_steps")

    def __init__(self, folder: str, purge_step: Optional[int], log):
        self.folder, self.purge_step, self.writers = folder, purge_step, {}
        try:
            from tensorboardX import SummaryWriter
        except ImportError:
            self.cls = None
            log("info: tensorboardX is not installed; no TensorBoard events (pip install 'jaxsoccer[tensorboard]')")
        else:
            self.cls = SummaryWriter

    def write(self, rows: List[Dict]) -> None:
        if self.cls is None:
            return
        for r in rows:
            key = (int(r["point"]), int(r["seed"]))
            if key not in self.writers:  # purge_step drops events a resumed run rewrites
                self.writers[key] = self.cls(os.path.join(self.folder, f"p{key[0]}_s{key[1]}"), purge_step=self.purge_step)
            w, step = self.writers[key], int(r["env_steps"])
            for k, v in r.items():
                if k not in self.SKIP and not k.startswith("hp:") and isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v):
                    w.add_scalar(k, float(v), step)
            w.flush()

    def close(self) -> None:
        for w in self.writers.values():
            w.close()

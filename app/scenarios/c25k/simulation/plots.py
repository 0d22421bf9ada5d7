"""The simulation's figures as PNG files: acceptance per session, and the action distributions
of the expert and of the autonomous learner side by side (the paper's Fig. 4 comparison)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def render(report: dict[str, Any], out: Path) -> list[Path]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as error:  # an optional extra: pip install '.[plots]'
        raise RuntimeError("plots need matplotlib: pip install 'insitu[plots]'") from error
    written: list[Path] = []

    acceptance = [a for a in report["acceptance_by_session"]]
    figure, axes = plt.subplots(figsize=(7, 3.6), dpi=120)
    axes.plot(
        range(1, len(acceptance) + 1),
        [a if a is not None else float("nan") for a in acceptance],
        marker="o",
    )
    axes.axhline(0.8, color="#999", linestyle="--", linewidth=1, label="target 0.8")
    axes.set(xlabel="supervised session", ylabel="suggestions accepted", ylim=(0, 1))
    axes.set_title(f"Acceptance by session (expert {report['expert']}, seed {report['seed']})")
    axes.legend(loc="lower right")
    figure.tight_layout()
    path = out / "acceptance.png"
    figure.savefig(path)
    plt.close(figure)
    written.append(path)

    expert, learner = report["expert_distribution"], report["autonomous_distribution"]
    labels = sorted(set(expert) | set(learner))
    if labels:
        figure, axes = plt.subplots(figsize=(max(7, len(labels) * 0.7), 4), dpi=120)
        x = range(len(labels))
        axes.bar(
            [i - 0.2 for i in x],
            [expert.get(k, 0) for k in labels],
            width=0.4,
            label="expert (supervised)",
        )
        axes.bar(
            [i + 0.2 for i in x],
            [learner.get(k, 0) for k in labels],
            width=0.4,
            label="learner (autonomous)",
        )
        axes.set_xticks(list(x), labels, rotation=40, ha="right")
        axes.set(ylabel="share of actions")
        divergence = report.get("distribution_divergence")
        axes.set_title(f"Action distributions, Jensen-Shannon divergence {divergence}")
        axes.legend()
        figure.tight_layout()
        path = out / "distributions.png"
        figure.savefig(path)
        plt.close(figure)
        written.append(path)
    return written

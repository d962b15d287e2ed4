"""The report's pictures: the training curves (``curves.png``, from the run's log) and the figure
like the paper's Figure 3 (``figure.png``: input | selected | FFD | final | ground truth, for test
samples picked by ``pick_rows``)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from service.geometry.graph import load_graph
from service.geometry.reconstruct import reconstruct
from training.evaluation.evaluate import Evaluation, OnnxBundle


def plot_curves(log: dict[str, Any], path: Path) -> Path | None:
    """Losses per epoch of each stage that ran (and the test accuracy of the classifier and of the
    joint stage) as a PNG."""
    stages = log.get("stages", {})
    shown = [s for s in ("cae", "classifier", "regressor", "finetune") if stages.get(s, {}).get("epochs")]
    if not shown:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(shown), figsize=(4.4 * len(shown), 3.6), squeeze=False)
    titles = {"cae": "autoencoder (MSE)", "classifier": "classifier (soft margin)", "regressor": "regressor (MSE)",
              "finetune": "joint fine-tuning (weighted sum)"}
    for ax, stage in zip(axes[0], shown, strict=True):
        epochs = stages[stage]["epochs"]
        x = [e["epoch"] for e in epochs]
        ax.plot(x, [e["train_loss"] for e in epochs], label="train")
        ax.plot(x, [e["test_loss"] for e in epochs], label="test")
        ax.set_yscale("log")
        later = [v for e in epochs[1:] for v in (e["train_loss"], e["test_loss"]) if np.isfinite(v) and v > 0]
        if later:  # the first epoch's loss (from the initial weights) would squash the rest
            ax.set_ylim(min(later) / 1.2, max(later) * 1.5)
        ax.set_xlabel("epoch")
        ax.set_title(titles[stage])
        if epochs and "test_accuracy" in epochs[0]:
            acc = ax.twinx()
            acc.plot(x, [100 * e["test_accuracy"] for e in epochs], color="tab:green", label="test accuracy")
            acc.set_ylabel("test accuracy (%)", color="tab:green")
            acc.set_ylim(0, 100)
        ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def pick_rows(samples: dict[str, np.ndarray], rows: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows,) test positions for the figure and (rows,) bool failure flags: successes (correctly
    classified, spread evenly over their dist_3D) and, a third of the rows, failures (the worst
    misclassified samples, else the worst reconstructions). Every misclassified row is flagged."""
    measured = np.flatnonzero(samples["measured"])
    rows = min(rows, len(measured))
    dist = samples["dist3d_full"]
    right = samples["predicted"] == samples["index"]
    wrong, correct = measured[~right[measured]], measured[right[measured]]
    n_fail = min(max(1, rows // 3), rows)
    fails = list(wrong[np.argsort(-dist[wrong], kind="stable")][:n_fail])
    correct = correct[np.argsort(dist[correct], kind="stable")]
    while len(fails) < n_fail and len(correct):
        fails, correct = [*fails, correct[-1]], correct[:-1]
    pool = correct
    if len(pool) < rows - len(fails):  # too few successes: the best of the misclassified too
        spare = wrong[~np.isin(wrong, fails)]
        pool = np.concatenate([pool, spare[np.argsort(dist[spare], kind="stable")]])
    n_ok = rows - len(fails)
    ok = pool[np.linspace(0, len(pool) - 1, n_ok).round().astype(int)] if n_ok and len(pool) else np.zeros(0, int)
    order = np.concatenate([ok, np.array(fails, int)]).astype(int)
    return order, np.isin(order, fails) | ~right[order]


def plot_figure(evaluation: Evaluation, path: Path, rows: int = 6) -> Path | None:
    """Paper Figure 3: input | selected | FFD | final | ground truth for a few test samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import trimesh

    from service.imaging.preprocess import preprocess
    from training.render import MeshRenderer, View

    test, s = evaluation.test, evaluation.samples
    if test is None:
        return None
    order, failed = pick_rows(s, rows)
    if len(order) == 0:
        return None
    graph, gt_graph = load_graph(evaluation.bundle / "graph.npz"), load_graph(evaluation.gt_graph)
    model = OnnxBundle(evaluation.bundle)
    kappa = model.infer(test.images[order], photo=test.background[order] != 0)["kappa"]
    fig, axes = plt.subplots(len(order), 5, figsize=(10, 2.1 * len(order)), squeeze=False)
    for r, (j, bad) in enumerate(zip(order, failed, strict=True)):
        c = int(s["predicted"][j])
        pred = reconstruct(graph, c, kappa[r], model.blend_gain, model.shrink(c), model.dp_bounds)
        truth = reconstruct(gt_graph, int(test.index[j]), test.kappa[j])
        view = View(*(float(v) for v in test.view[j]))
        panels = [test.images[j]] + [
            preprocess(MeshRenderer(trimesh.Trimesh(v, f, process=False), supersample=2).render(view))
            for v, f in ((pred.template, pred.faces), (pred.ffd, pred.faces), (pred.final, pred.faces),
                         (truth.final, truth.faces))]
        for c, (ax, image) in enumerate(zip(axes[r], panels, strict=True)):
            ax.imshow(image, cmap="gray", vmin=0, vmax=255)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(("(a) input", "(b) selected", "(c) FFD", "(d) final", "(e) ground truth")[c])
        colour = "tab:red" if bad else "tab:blue"
        axes[r][0].set_ylabel(f"#{int(test.sample_id[j])}\nc={int(s['predicted'][j])} (true {int(test.index[j])})",
                              color=colour, fontsize=8)
        axes[r][3].set_xlabel(f"dist {s['dist3d_full'][j]:.3f}  IoU {s['iou_full'][j]:.2f}", color=colour, fontsize=8)
        for ax in axes[r]:
            for spine in ax.spines.values():
                spine.set_edgecolor(colour)
                spine.set_linewidth(2 if bad else 0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path

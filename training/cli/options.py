"""Argument types and option groups that several ``image2mesh`` sub-commands share, and what they
turn into (a ``TrainConfig``, ``EvalSettings``). Named here, not imported from the stages, so that
``--help`` never imports torch or the sampler (tests check the names against the stages')."""
from __future__ import annotations

import argparse
import os
import sys

#: the sampler's default, named here so that --help does not import the sampler (a test checks it)
LABEL_MARGIN = 0.75
LABEL_MARGIN_HELP = ("keep a draw only if its mesh is nearer to its node than M times the distance to any other node "
                     "(default %(default)s; 1: nearest only)")
#: the training presets and classifier losses (a test checks them against ``training.learn.train.PRESETS``
#: and ``training.learn.nets.classifier.LOSSES``)
PRESET_NAMES = ("fast", "standard", "paper")
CLASSIFIER_LOSSES = ("multilabel_soft_margin", "cross_entropy")
CAE_TARGETS = ("input", "clean")
HEADS_ON = ("all", "clean")


def progress_bar(desc: str, total: int, unit: str = "node"):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)


def label_margin(text: str) -> float:
    """argparse type of ``--label-margin``: a float in (0, 1], as ``SamplerSettings`` checks it."""
    from training.data.sampler import SamplerSettings

    try:
        return SamplerSettings(label_margin=float(text)).label_margin
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).replace("label_margin", "the label margin")) from None


def axis(text: str) -> str:
    from service.geometry.frame import parse_axis

    if text != "auto":
        try:
            parse_axis(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return text


def mesh_options(p: argparse.ArgumentParser, *, vertices: str = "2500") -> None:
    """How to read a folder of the user's meshes: their axes and the vertex budget per node."""
    p.add_argument("--up", type=axis, default="+y", help="the input's up axis: +x, -x, +y, -y, +z or -z (default +y)")
    p.add_argument("--front", type=axis, default="-z",
                   help="the axis the input's objects face, or 'auto' to detect the mirror plane (default -z)")
    p.add_argument("--vertices", type=int, default=None, help=f"vertex budget per node (default {vertices})")


def training_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", choices=PRESET_NAMES, default="standard",
                   help="fast: tests and CI; standard: shipped bundles; paper: the paper's epochs (default standard)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cae-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--classifier-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--regressor-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--cae-batch-size", type=int, default=None)
    p.add_argument("--head-batch-size", type=int, default=None)
    p.add_argument("--classifier-loss", choices=CLASSIFIER_LOSSES, default=None,
                   help="multilabel_soft_margin (the paper's, default) or cross_entropy (an option to compare)")
    p.add_argument("--latent-norm", action=argparse.BooleanOptionalAction, default=None,
                   help="standardise the latent at the heads' input (beyond the paper; default: the preset's, "
                        "on in fast and standard)")
    p.add_argument("--finetune-epochs", type=int, default=None,
                   help="epochs of the joint fine-tuning stage after the paper's (beyond the paper; 0: off; "
                        "standard's default 4)")
    p.add_argument("--encoder-channels", type=int, nargs=3, default=None, metavar=("C1", "C2", "C3"),
                   help="widths of the encoder's convolutions (beyond the paper when wider; default the paper's "
                        "8 16 32; C3 must stay 32, the latent's)")
    p.add_argument("--cae-target", choices=CAE_TARGETS, default=None,
                   help="what the autoencoder draws: input (the image, the paper's) or clean (the sample's clean "
                        "render, where the data set has photo-like samples; default: the preset's, clean in fast and "
                        "standard)")
    p.add_argument("--heads-on", choices=HEADS_ON, default=None,
                   help="the samples the classifier and regressor learn from: all, or clean (the renders on white "
                        "only; photo-like ones then shape the latent through the autoencoder; beyond the paper; "
                        "default all)")
    p.add_argument("--align-weight", type=float, default=None, metavar="W",
                   help="joint stage: weight of the distance of each latent from its clean render's latent (beyond "
                        "the paper; needs clean-render targets; default 0, off)")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default 1)")


def export_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--version", default=None, help="bundle version label (default: UTC date and time)")
    p.add_argument("--quantize", action="store_true",
                   help="store the heads' Gemm/MatMul weights as int8 (one scale per output channel)")
    p.add_argument("--quantize-heads", nargs="+", choices=("classifier", "regressor"),
                   default=["classifier", "regressor"],
                   help="the heads --quantize stores as int8 (default both; a float32 classifier keeps every "
                        "predicted node)")
    p.add_argument("--graph-float16", action="store_true", help="store the graph's float arrays as float16")
    p.add_argument("--blend-gain", type=float, default=None,
                   help="the bundle's blend gain in [0, 1] (1: the paper's blend; default: picked on fresh samples)")
    p.add_argument("--no-mirror", dest="mirror", action="store_false",
                   help="serve each image in one pass, as the paper does (default: average its answers with its "
                        "left-right mirror image's)")
    p.add_argument("--no-node-gains", dest="node_gains", action="store_false",
                   help="serve the regressed kappa as it is, as the paper does (default: shrink it towards the "
                        "selected node by a gain fitted per node on fresh samples)")


def eval_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--geometry-limit", type=int, default=None,
                   help="measure meshes on at most this many test samples (0: all; the other metrics use all; "
                        "default: that of the build preset named like the training preset, 300 for standard, "
                        "40 for fast)")
    p.add_argument("--workers", type=int, default=None, help="processes for the mesh measures (default: all cores)")
    p.add_argument("--figure-rows", type=int, default=6, help="test samples in the report's figure")
    p.add_argument("--no-progress", action="store_true")



def eval_settings(args: argparse.Namespace, default_limit: int | None = None, confidence: int | None = None):
    from training.evaluation.evaluate import EvalSettings

    limit = args.geometry_limit if args.geometry_limit is not None else default_limit
    return EvalSettings(geometry_limit=None if limit == 0 else limit, workers=args.workers or os.cpu_count() or 1,
                        confidence_samples=confidence)


def train_config(args: argparse.Namespace):
    from training.learn.train import preset

    return preset(args.preset, seed=args.seed, cae_epochs=args.cae_epochs, classifier_epochs=args.classifier_epochs,
                  regressor_epochs=args.regressor_epochs, cae_batch_size=args.cae_batch_size,
                  head_batch_size=args.head_batch_size, classifier_loss=args.classifier_loss,
                  latent_norm=args.latent_norm, finetune_epochs=args.finetune_epochs,
                  encoder_channels=tuple(args.encoder_channels) if args.encoder_channels else None,
                  cae_target=args.cae_target, heads_on=args.heads_on, align_weight=args.align_weight,
                  threads=args.threads)

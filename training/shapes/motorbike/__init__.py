"""Procedural motorbikes: sport, cruiser, scooter, classic scooter, power cruiser, dirt, touring and
naked (roadster) bikes.

Built in metres. A bike runs along Z with the front axle at z = 0 and the rear axle at
z = wheelbase (the front wheel towards -Z); both tyres stand on the ground plane y = 0. Every
part is centred on X = 0 (wheels, frame spine, bodywork hulls) or built at x > 0 and mirrored
(fork legs, swingarm arms, pipes, pegs, mirrors), so twin exhausts stand in for one-sided ones.

The sub-types differ in topology, not only in proportions:

- sport: full fairing (or an upper fairing only, headers on show) and screen, clip-on bars, fat
  rear tyre, cast wheels, humped tail; side, under-seat or belly exhaust; one or two headlights;
  optional hugger.
- touring: wide fairing with a tall screen, panniers, optional top box, boxer cylinders and
  crash bars, upright bars, two-level seat; or an adventure tourer: tall, 21" wire-spoked front
  wheel, small fairing with a beak, aluminium cases, skid plate.
- naked: no fairing, round headlight, flat bar on risers, exposed (optionally finned) engine
  with headers and radiator, trellis or twin-spar frame, optional flyscreen.
- cruiser: long and low, raked fork, teardrop tank, V-twin, deep fenders, wide pulled-back bars,
  wire/cast/disc wheels, twin shotgun pipes; optional screen, sissy bar, saddlebags.
- power cruiser: the cruiser's long raked chassis on a fat rear tyre and disc or cast wheels, a
  wide liquid-cooled V-twin behind a shrouded radiator, a long airbox cover for a tank, a low
  scooped seat on a short tail over a bobbed fender, big low mufflers, a drag bar.
- scooter: small cast or disc wheels, step-through floor (or a centre tunnel), leg shield with a
  nose panel, bulbous rear body, handlebar cowl; optional screen and top box.
- classic scooter (Vespa-like): tiny disc wheels, a deep helmet fender on a trailing link, an
  S-curved leg shield with a horn-cast rib, a flat floor with running boards (or a centre tunnel),
  side cowls from teardrop bulges to slab sides over the rear wheel, a bench seat or a solo saddle
  with a rack, a handlebar casing with the headlight on top; optional screen, mirrors, top box.
- dirt: tall, long-travel upside-down fork, knobby wire-spoked tyres (or a supermoto on 17" cast
  wheels), high front fender, number plate, radiator shrouds, long flat seat, upswept tail, high
  pipes, mono-shock; enduros add a headlight, tail light and mirrors.
"""
from __future__ import annotations

import numpy as np
import trimesh

from training.shapes.mesh_tools import sliver_free_mesh

from .classic import _classic_scooter
from .cruiser import _cruiser, _power_cruiser
from .dirt import _dirt
from .road import _road
from .scooter import _scooter

VARIANTS: tuple[str, ...] = (
    "sport", "cruiser", "scooter", "classic_scooter", "power_cruiser", "dirt", "touring", "naked",
)


def make(rng: np.random.Generator, variant: str) -> trimesh.Trimesh:
    """One watertight, mirror-symmetric motorbike of ``variant`` (metres, +Y up, front towards -Z)."""
    if variant in ("sport", "touring", "naked"):
        parts = _road(rng, variant)
    elif variant == "cruiser":
        parts = _cruiser(rng)
    elif variant == "scooter":
        parts = _scooter(rng)
    elif variant == "power_cruiser":
        parts = _power_cruiser(rng)
    elif variant == "classic_scooter":
        parts = _classic_scooter(rng)
    elif variant == "dirt":
        parts = _dirt(rng)
    else:
        raise ValueError(f"unknown motorbike variant {variant!r}; expected one of {', '.join(VARIANTS)}")
    return sliver_free_mesh(parts)

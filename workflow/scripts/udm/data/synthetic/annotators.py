"""Simulated crowd workers and the descriptions they write.

Each annotator has habits drawn once: how often they name the object, its
colour (some never do), a wrong colour, a shape word; how verbose they are;
their favourite frames; how often they misspell (some often, and they repeat
their own misspellings).  Habit probabilities are Beta-distributed around the
configured population shares, so the shares over all descriptions match the
configuration while individual workers differ.

Instances differ too (`InstanceProfile`): wrong colours are perceptual
confusions, so each instance has its own small set of confusable neighbour
colours (closest to its rendered albedo first) and its own Beta-distributed
propensity to be given one (most instances rarely, a few often); class-name
confusions, generic nouns and filler words (size, lighting, "table") get
instance-specific Gamma weights, and filler words annotator-specific ones, so
no such word reaches every instance.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from functools import cache
from itertools import accumulate

import cv2
import numpy as np
import pandas as pd

from udm.core.seeds import rng
from udm.data.synthetic.classes import NEIGHBOURS, PALETTE, ClassSpec
from udm.data.synthetic.language import Plan, misspell, realize
from udm.data.synthetic.lexicon import COLOURS, EXTRAS_POST, EXTRAS_PRE, FRAMES, GENERIC, NOUNS, PREDICATIVE, RARE


@dataclass(frozen=True)
class Annotator:
    annotator_id: str
    activity: float
    p_name: float
    p_colour: float
    p_wrong: float
    p_shape_block: float
    p_shape_other: float
    verbosity: float
    typo_rate: float
    frame_weights: np.ndarray
    filler_habits: dict  # pool name -> Gamma weights over that pool's entries
    rare_vocabulary: tuple[str, ...]  # the unusual words this worker uses


@dataclass(frozen=True)
class InstanceProfile:
    """What one instance invites people to say, beyond its class and colour."""

    wrong_rate: float  # P(a wrong colour) for an annotator of average habit (before clipping at 1)
    confusable: tuple[str, ...]  # the neighbour colours this instance is mistaken for
    confusable_weights: np.ndarray
    confusion_weights: np.ndarray  # multipliers of spec.confusions
    generic_weights: np.ndarray  # multipliers of spec.generic
    pre_weights: np.ndarray  # multipliers of the pre-modifier pool (common + kind)
    post_weights: np.ndarray  # multipliers of EXTRAS_POST


def _beta(g: np.random.Generator, mean: float, concentration: float) -> float:
    mean = float(np.clip(mean, 1e-3, 1 - 1e-3))
    return float(g.beta(mean * concentration, (1 - mean) * concentration))


def make_annotators(n: int, lang: str, p: dict, seed: int) -> list[Annotator]:
    k = p["annotator_concentration"]
    no_colour = p["p_annotator_no_colour"]
    out = []
    for i in range(n):
        g = rng(seed, "annotator", lang, i)
        silent = g.random() < no_colour
        frames = np.array([w for _, w in FRAMES[lang]], float)
        pools = {**EXTRAS_PRE[lang], "post": EXTRAS_POST[lang]}
        out.append(
            Annotator(
                annotator_id=f"{lang}-a{i:03d}",
                activity=float(g.lognormal(0, 0.8)),
                p_name=_beta(g, p["p_name_class"], k),
                p_colour=0.0 if silent else _beta(g, p["p_true_colour"] / (1 - no_colour), k),
                p_wrong=_beta(g, p["p_wrong_colour"], k),
                p_shape_block=_beta(g, p["p_shape_word_block"], k),
                p_shape_other=_beta(g, p["p_shape_word_other"], k),
                verbosity=float(g.lognormal(0, 0.2)),
                typo_rate=float(min(0.5, g.gamma(0.6, p["typo_rate"] / 0.6))),
                frame_weights=g.dirichlet(frames / frames.sum() * p["frame_habit_concentration"]),
                filler_habits={name: _gamma(g, p["filler_habit_shape"], len(pool)) for name, pool in pools.items()},
                rare_vocabulary=_rare_vocabulary(g, RARE[lang], p["rare_vocabulary_size"], p["rare_word_zipf"]),
            )
        )
    return out


def _rare_vocabulary(g: np.random.Generator, words: tuple[str, ...], size: int, exponent: float) -> tuple[str, ...]:
    """A worker's own unusual words, drawn Zipf-like (a few words are common to many workers)."""
    w = np.arange(1, len(words) + 1, dtype=float) ** -exponent
    idx = g.choice(len(words), size=min(size, len(words)), replace=False, p=w / w.sum())
    return tuple(words[int(i)] for i in idx)


def _gamma(g: np.random.Generator, shape: float, n: int) -> np.ndarray:
    """n positive weights of mean 1; a small shape makes a few of them dominate."""
    return g.gamma(shape, 1 / shape, size=n) + 1e-9


# words of filler phrases that are not what the phrase is about
_FUNCTION_WORDS = frozenset(
    """a an the on in at of with from against very muy de del la el en sobre con
    desde una un बहुत पर रख{aa} हु{AA} के की का""".split()
)


def _salience(g: np.random.Generator, shape: float, pool: list[tuple[str, float]]) -> np.ndarray:
    """Instance weights of filler entries, shared by entries with the same content
    word ("on a table" / "on the table", "small" / "very small"), so that the
    word itself, not just one phrasing, is salient for some instances only."""
    keys = [next((w for w in text.split() if w not in _FUNCTION_WORDS), text) for text, _ in pool]
    unique = sorted(set(keys))
    w = dict(zip(unique, _gamma(g, shape, len(unique))))
    return np.array([w[k] for k in keys])


# CIELAB distances (Delta E 76): ~25 is a clearly different hue step
_CLOSENESS_LAB = 40.0  # how fast a farther neighbour becomes a less likely confusion
_AMBIGUITY_LAB = 20.0  # how fast a wider margin to the nearest neighbour lowers the wrong-colour rate
_GENERIC_SALIENCE_SHAPE = 1.0  # Gamma shape of instance weights on generic nouns


def _lab(rgb) -> np.ndarray:
    return cv2.cvtColor(np.asarray(rgb, np.float32).reshape(1, 1, 3), cv2.COLOR_RGB2Lab)[0, 0].astype(float)


def _confusable(g: np.random.Generator, colour: str, albedo, p: dict) -> tuple[tuple[str, ...], np.ndarray, float]:
    """1..k neighbours of the true colour, perceptually closer ones (CIELAB
    distance to the rendered albedo) likelier: a yellowish lime is called yellow,
    not blue.  Also returns the instance's ambiguity in (0, 1]: near 1 when the
    albedo is about as close to a neighbour as to its own colour (an orange-ish
    carrot), small for a pure toy-block colour."""
    options = NEIGHBOURS[colour]
    base = _lab(PALETTE[colour] if albedo is None else albedo)
    dist = np.array([np.linalg.norm(base - _lab(PALETTE[c])) for c in options])
    own = float(np.linalg.norm(base - _lab(PALETTE[colour])))
    ambiguity = float(np.exp(-max(dist.min() - own, 0.0) / _AMBIGUITY_LAB))
    # NEIGHBOURS lists the usual confusion first (purple things are called
    # "red" more often than "black": red cabbage, red plums)
    w = np.exp(-(dist - dist.min()) / _CLOSENESS_LAB) / np.arange(1, len(options) + 1) ** 2
    k = int(g.integers(1, min(p["confusable_colours_max"], len(options)) + 1))
    idx = g.choice(len(options), size=k, replace=False, p=w / w.sum())
    chosen = tuple(options[int(i)] for i in idx)
    return chosen, _gamma(g, 1.0, k) * w[idx], ambiguity


def _wrong_scale(rates: np.ndarray, factors: np.ndarray, weights: np.ndarray, target: float) -> float:
    """s with mean_i sum_a w_a min(1, s r_i f_a) = target (bisection), so that
    clipping at 1 does not lower the overall wrong-colour share."""

    def share(s: float) -> float:
        return float(np.mean(np.minimum(1.0, s * rates[:, None] * factors[None, :]) @ weights))

    if target <= 0 or not rates.any():
        return 0.0
    lo, hi = 0.0, 1.0
    while share(hi) < target and hi < 1e6:
        hi *= 2
    for _ in range(50):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if share(mid) < target else (lo, mid)
    return hi


def instance_profiles(
    instances: pd.DataFrame,
    colours: dict[str, str],
    specs: dict[str, ClassSpec],
    lang: str,
    p: dict,
    seed: int,
    annotators: list[Annotator],
    activity: np.ndarray,
    albedos: dict | None = None,
) -> dict[str, InstanceProfile]:
    """Per-instance propensities.  Colour confusions are perceptual, so they are
    seeded without the language (the same tomato looks orange-ish to everyone);
    word weights are per language.  Wrong-colour propensities are Beta draws
    rescaled so that the expected share over these annotators is ``p_wrong_colour``."""
    k = p["wrong_colour_instance_concentration"]
    raw = {}
    for iid in instances.instance_id:
        g = rng(seed, "wrong_colour", iid)
        rate = _beta(g, p["p_wrong_colour"], k)
        confusable, cw, ambiguity = _confusable(g, colours[iid], None if albedos is None else albedos[iid], p)
        raw[iid] = (rate * ambiguity, (confusable, cw))
    factors = np.array([a.p_wrong for a in annotators]) / max(p["p_wrong_colour"], 1e-9)
    scale = _wrong_scale(np.array([r for r, _ in raw.values()]), factors, activity, p["p_wrong_colour"])
    shape = p["word_salience_shape"]
    out = {}
    for iid, cls in zip(instances.instance_id, instances["class"]):
        spec = specs[cls]
        g = rng(seed, "salience", lang, iid)
        rate, (confusable, cw) = raw[iid]
        out[iid] = InstanceProfile(
            wrong_rate=rate * scale,
            confusable=confusable,
            confusable_weights=cw,
            confusion_weights=_gamma(g, shape, len(spec.confusions)),
            # generic nouns ("block", "cube", "toy") vary less by instance than fillers
            generic_weights=_gamma(g, _GENERIC_SALIENCE_SHAPE, len(spec.generic)),
            pre_weights=_salience(g, shape, EXTRAS_PRE[lang]["common"] + EXTRAS_PRE[lang][spec.kind]),
            post_weights=_salience(g, shape, EXTRAS_POST[lang]),
        )
    return out


def _pick(g: np.random.Generator, items, weights):
    """``items[g.choice(len(items), p=w / w.sum())]`` with the same draw and
    result, without choice's argument checks (most of its cost on a few weights):
    choice's own steps, cumsum of p scaled to end at 1 and a right-sided search
    for one uniform, in plain floats (sequential sums and divisions, as numpy's)."""
    w = np.asarray(weights, float)
    cdf = list(accumulate((w / w.sum()).tolist()))
    total = cdf[-1]
    return items[bisect_right([c / total for c in cdf], g.random())]


def _colour_word(g, lang: str, colour: str) -> str:
    variants = COLOURS[lang][colour]
    if len(variants) == 1 or g.random() < 0.85:
        return variants[0]
    return variants[1 + int(g.integers(len(variants) - 1))]


def _wrong_colour(g, colour: str, profile: InstanceProfile, palette: tuple[str, ...], p_random: float) -> str:
    """Mostly one of the instance's confusable neighbours; rarely any colour (slips)."""
    others = [c for c in palette if c != colour]
    if others and g.random() < p_random:
        return others[int(g.integers(len(others)))]
    return _pick(g, profile.confusable, profile.confusable_weights)


def plan_description(
    g,
    a: Annotator,
    spec: ClassSpec,
    colour: str,
    lang: str,
    p: dict,
    palette: tuple[str, ...],
    profile: InstanceProfile,
) -> Plan:
    """Decide what this annotator says about this instance (language-neutral
    choices; words picked from the language's lexicon)."""
    u = g.random()
    noun = None
    confusions = [
        (c, w * m)
        for c, m in zip(spec.confusions, profile.confusion_weights)
        if c[2] is None or c[2] == colour
        for w in (c[1],)
    ]
    if u < a.p_name:
        names = NOUNS[lang][spec.name]
        text, gender, _ = _pick(g, names, [w for *_, w in names])
        noun = (text, gender)
    elif confusions and u < a.p_name + p["p_confusion"]:
        key = _pick(g, [c[0] for c, _ in confusions], [w for _, w in confusions])
        text, gender, _ = NOUNS[lang][key][0]
        noun = (text, gender)
    elif g.random() < p["p_generic_noun"]:
        weights = [GENERIC[lang][k][2] * m for k, m in zip(spec.generic, profile.generic_weights)]
        text, gender, _ = GENERIC[lang][_pick(g, spec.generic, weights)]
        noun = (text, gender)
    colours = []
    if g.random() < a.p_colour:
        colours.append(_colour_word(g, lang, colour))
    if g.random() < min(1.0, profile.wrong_rate * a.p_wrong / max(p["p_wrong_colour"], 1e-9)):
        wrong = _colour_word(g, lang, _wrong_colour(g, colour, profile, palette, p["p_wrong_colour_random"]))
        colours.insert(int(g.integers(len(colours) + 1)), wrong)
    p_shape = a.p_shape_block if spec.kind == "block" else a.p_shape_other
    shape = None
    if g.random() < p_shape:
        shape = _pick(g, [s for s, _ in spec.shape_words], [w for _, w in spec.shape_words])
    if noun is not None:
        frame = _pick(g, _frame_texts(lang), a.frame_weights)
    else:
        frame = _pick(g, *_predicative_pool(lang))
    return Plan(
        frame=frame,
        noun=noun,
        colours=colours,
        shape=shape,
        colour_phrase=g.random() < (0.4 if lang == "hi" else 0.1 if lang == "es" else 0.0),
    )


# texts and lexicon weights of the word pools, built once per language (and
# object kind) instead of once per description


@cache
def _pre_pool(lang: str, kind: str) -> tuple[tuple[str, ...], np.ndarray]:
    pool = EXTRAS_PRE[lang]["common"] + EXTRAS_PRE[lang][kind]
    return tuple(t for t, _ in pool), _frozen(np.array([w for _, w in pool], float))


@cache
def _post_pool(lang: str) -> tuple[tuple[str, ...], np.ndarray]:
    pool = EXTRAS_POST[lang]
    return tuple(t for t, _ in pool), _frozen(np.array([w + 0.01 for _, w in pool], float))


@cache
def _frame_texts(lang: str) -> tuple[str, ...]:
    return tuple(f for f, _ in FRAMES[lang])


@cache
def _predicative_pool(lang: str) -> tuple[tuple[str, ...], tuple[float, ...]]:
    return tuple(f for f, _ in PREDICATIVE[lang]), tuple(w for _, w in PREDICATIVE[lang])


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def write_description(
    g,
    a: Annotator,
    plan: Plan,
    spec: ClassSpec,
    lang: str,
    p: dict,
    target_words: float,
    habitual: dict,
    profile: InstanceProfile,
) -> str:
    """Realize the plan, pad it with modifiers to the annotator's length, add typos.
    Filler weights = lexicon weight x annotator habit x instance salience."""
    length = max(1, int(round(g.normal(target_words * a.verbosity, p["words_sd"]))))
    pre_texts, pre_lexicon = _pre_pool(lang, spec.kind)
    post_texts, post_lexicon = _post_pool(lang)
    habit = np.concatenate([a.filler_habits["common"], a.filler_habits[spec.kind]])
    pre_w = pre_lexicon * habit * profile.pre_weights
    post_w = post_lexicon * a.filler_habits["post"] * profile.post_weights
    text = realize(plan, lang)
    for _ in range(6):
        if len(text.split()) >= length:
            break
        r = g.random()
        if r < p["p_rare_word"]:
            vocabulary = a.rare_vocabulary
            extra, where = vocabulary[int(g.integers(len(vocabulary)))], plan.pre
        elif r < 0.75 or not EXTRAS_POST[lang] or plan.noun is None:
            extra, where = _pick(g, pre_texts, pre_w), plan.pre
        else:
            extra, where = _pick(g, post_texts, post_w), plan.post
        if extra in plan.pre or extra in plan.post:
            continue  # nobody writes "big big"
        if where is plan.pre:
            where.insert(0, extra)
        else:
            where.append(extra)
        text = realize(plan, lang)
    words = text.split()
    for i, word in enumerate(words):
        if g.random() < a.typo_rate:
            key = (a.annotator_id, word)
            if key in habitual and g.random() < p["p_habitual_typo"]:
                words[i] = habitual[key]
            else:
                words[i] = misspell(word, lang, g)
                habitual.setdefault(key, words[i])
    text = " ".join(words)
    if lang != "hi" and g.random() < p["p_capitalized"]:
        text = text[0].upper() + text[1:]
    if g.random() < p["p_full_stop"]:
        text += "।" if lang == "hi" else "."
    return text


def _count(g, lo: int, mean: float, hi: int) -> int:
    """A count in [lo, hi] with the given mean (scaled Beta)."""
    if hi <= lo:
        return lo
    m = float(np.clip((mean - lo) / (hi - lo), 0.02, 0.98))
    return int(round(lo + (hi - lo) * g.beta(m * 4, (1 - m) * 4)))


def describe_instances(
    instances: pd.DataFrame,
    colours: dict[str, str],
    specs: dict[str, ClassSpec],
    lang: str,
    p: dict,
    seed: int,
    palette: tuple[str, ...],
    albedos: dict | None = None,
) -> pd.DataFrame:
    """All descriptions of all instances in one language; ``albedos`` (instance
    -> rendered RGB) steer which neighbour colours an instance is mistaken for
    (None: the palette colour)."""
    lo, mean, hi = p["descriptions_per_instance"][lang]
    counts = {iid: _count(rng(seed, "n_descriptions", lang, iid), lo, mean, hi) for iid in instances.instance_id}
    total = sum(counts.values())
    n_annot = max(hi + 1, int(np.ceil(total / p["descriptions_per_annotator"])))
    annotators = make_annotators(n_annot, lang, p, seed)
    activity = np.array([a.activity for a in annotators])
    activity /= activity.sum()
    profiles = instance_profiles(instances, colours, specs, lang, p, seed, annotators, activity, albedos)
    target = p["words_per_description"][lang]
    # the padding length is calibrated so that the realized mean words per
    # description meets the configured one (cores can already be longer)
    pad_to, previous = target, None
    for _ in range(3):
        rows = _describe(
            instances, counts, annotators, activity, specs, colours, lang, p, seed, palette, pad_to, profiles
        )
        realized = float(np.mean([len(r[4].split()) for r in rows]))
        if abs(realized - target) < 0.05:
            break
        slope = 0.5  # padding moves the mean about half as much (cores can be longer)
        if previous is not None and abs(pad_to - previous[0]) > 1e-6:
            slope = float(np.clip((realized - previous[1]) / (pad_to - previous[0]), 0.1, 1.0))
        previous = (pad_to, realized)
        pad_to += (target - realized) / slope
    return pd.DataFrame(rows, columns=["description_id", "instance_id", "language", "annotator", "text"])


def _describe(instances, counts, annotators, activity, specs, colours, lang, p, seed, palette, pad_to, profiles):
    habitual: dict = {}
    rows = []
    for iid, cls in zip(instances.instance_id, instances["class"]):
        g = rng(seed, "descriptions", lang, iid)
        who = g.choice(len(annotators), size=counts[iid], replace=False, p=activity)
        for k, ai in enumerate(who):
            a = annotators[int(ai)]
            plan = plan_description(g, a, specs[cls], colours[iid], lang, p, palette, profiles[iid])
            text = write_description(g, a, plan, specs[cls], lang, p, pad_to, habitual, profiles[iid])
            rows.append((f"{lang}-{iid}-{k + 1:03d}", iid, lang, a.annotator_id, text))
    return rows

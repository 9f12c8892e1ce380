"""Checks that need more than one field: references to the skeleton, plugins against it, the graph.

They run on the raw data piece by piece, so they also run when other parts
of the spec are invalid: every problem is reported in one pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ValidationError

from motionspec.registry.suggest import did_you_mean
from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.yamlio import PathKey, SourceMap

if TYPE_CHECKING:
    from motionspec.skeleton.model import Skeleton


@dataclass(frozen=True)
class PluginFailure(Diagnostic):
    """A problem caused by a plugin's own code, not by the spec: loading the spec then exits 4, not 1."""


def semantic_diagnostics(raw: dict, smap: SourceMap, task_model: type[BaseModel],
                         context: dict | None = None) -> list[Diagnostic]:
    """Every cross-reference problem in the parts of ``raw`` that are valid on their own.

    ``context`` is the validation context of the spec (file access, landmark references); by default the
    file-access part of ``smap``.
    """
    out: list[Diagnostic] = []
    _CONTEXT.clear()
    _CONTEXT.update(context if context is not None else smap.path_context())

    def add(path: PathKey, message: str, hint: str = "") -> None:
        line, col = smap.locate(path)
        out.append(Diagnostic(smap.file_for(path), line, col, path, message, hint))

    def fail(path: PathKey, message: str, hint: str = "") -> None:
        line, col = smap.locate(path)
        out.append(PluginFailure(smap.file_for(path), line, col, path, message, hint))

    def where(path: PathKey) -> str:
        line, _ = smap.locate(path)
        return smap.file_for(path) + (f":{line}" if line is not None else "")

    skeleton = _skeleton_or_report(raw.get("skeleton"), add)
    if skeleton is not None:
        _check_load(raw.get("load"), skeleton, add, raw.get("phases"))
        _check_terms(raw.get("phases"), task_model, skeleton, add, fail, _phase_infos(raw, skeleton),
                     has_load=raw.get("load") is not None)
        _check_contacts(raw.get("phases"), skeleton, add)
        _check_analysis(raw.get("analysis"), skeleton, add)
    _check_graph(raw, add)
    _check_ergonomics(raw, add)
    _check_strategy(raw, add, where)
    _check_multistart(raw, add)
    return out


_CONTEXT: dict = {}


def _list(value: Any) -> list:
    """``value`` if it is a list, else no items: anything else is a schema error the model reports."""
    return value if isinstance(value, list) else []


def _valid(model: type[BaseModel], data: Any) -> Any:
    try:
        return model.model_validate(data, context=_CONTEXT)
    except ValidationError:
        return None


def _skeleton_or_report(raw_skeleton: Any, add) -> "Skeleton | None":
    from motionspec.errors import PluginError, SkeletonError
    from motionspec.registry import skeletons
    from motionspec.skeleton.build import build_skeleton, tree_problems
    from motionspec.spec.models import SkeletonSpec

    spec = _valid(SkeletonSpec, raw_skeleton)
    if spec is None:
        return None
    if spec.tree is not None:
        problems = tree_problems(spec.tree)
        for path, message, hint in problems:
            add(("skeleton", "tree", *path), message, hint)
        if problems:
            return None
    elif spec.preset not in skeletons:
        add(("skeleton", "preset"), f"unknown skeleton preset {spec.preset!r}",
            did_you_mean(spec.preset or "", skeletons.names(), "skeleton preset"))
        return None
    try:
        return build_skeleton(spec)
    except ValidationError as exc:
        for err in exc.errors(include_url=False):
            add(("skeleton", "options", *err["loc"]), err["msg"], f"see 'motionspec plugins show {spec.preset}'")
    except (SkeletonError, PluginError) as exc:
        add(("skeleton",), str(exc), "")
    return None


def _check_load(raw_load: Any, skeleton: "Skeleton", add, raw_phases: Any = None) -> None:
    from motionspec.spec.models import LoadSpec

    load = _valid(LoadSpec, raw_load) if raw_load is not None else None
    if load is None:
        return
    if load.mass_bounds is not None and isinstance(raw_phases, dict) and len(raw_phases) > 1:
        add(("load", "mass"), f"a free load mass needs a single-phase task; this one has {len(raw_phases)} phases "
            f"({', '.join(map(str, raw_phases))})",
            "give the mass a value (e.g. 'mass: 15 kg'), or solve the phase that decides it on its own")
    two = len(load.grip.points) == 2
    for i, name in enumerate(load.grip.points):
        if name not in skeleton.points:
            grips = [p.name for p in skeleton.points_of_kind("grip")]
            add(("load", "grip", "point", *((i,) if two else ())), f"skeleton {skeleton.name!r} has no point {name!r}",
                did_you_mean(name, grips, "grip point"))


def _check_analysis(raw_analysis: Any, skeleton: "Skeleton", add) -> None:
    """``analysis: grf`` needs a floating base and feet with contact points (motion.grf): said before solving."""
    if not isinstance(raw_analysis, dict) or raw_analysis.get("grf", None) is None:
        return
    if not skeleton.floating_dofs:
        add(("analysis", "grf"), f"ground reactions cannot be estimated for skeleton {skeleton.name!r}: it has no "
            "floating base (its feet are fixed to the world)",
            "remove 'analysis: grf', or use a model with a floating base (sagittal-14dof, spatial-40dof)")
    elif not any(foot.force_points() for foot in skeleton.roles.feet):
        add(("analysis", "grf"), f"ground reactions cannot be estimated for skeleton {skeleton.name!r}: it declares "
            "no feet with contact points", "remove 'analysis: grf', or give the skeleton feet with contact points")


def _entry_models(task_model: type[BaseModel], key: str) -> dict[str, type[BaseModel]]:
    """Plugin name -> entry model, read from the task model's cost/constraint unions."""
    import typing

    phase_model = typing.get_args(task_model.model_fields["phases"].annotation)[1]
    union = typing.get_args(phase_model.model_fields[key].annotation)[0]
    members = typing.get_args(typing.get_args(union)[0])
    out = {}
    for member in members:
        model = typing.get_args(member)[0] if typing.get_origin(member) is typing.Annotated else member
        if getattr(model, "plugin_class", None) is not None:
            out[typing.get_args(model.model_fields["name"].annotation)[0]] = model
    return out


def _phase_infos(raw: dict, skeleton: "Skeleton") -> dict[str, Any]:
    """Phase name -> ``PhaseInfo`` (what a plugin's ``check`` may know about its phase), from the raw spec."""
    from motionspec.registry.types import PhaseInfo
    from motionspec.spec.models import EdgeSpec, LoadSpec
    from motionspec.transcription.base import node_grid

    load = None
    load_spec = _valid(LoadSpec, raw.get("load")) if raw.get("load") is not None else None
    if load_spec is not None and all(name in skeleton.points for name in load_spec.grip.points):
        from motionspec.skeleton.build import build_load

        load = build_load(load_spec, skeleton)
    graph = raw.get("graph") if isinstance(raw.get("graph"), dict) else {}
    edges = [e for e in (_valid(EdgeSpec, r) for r in _list(graph.get("edges"))) if e is not None]
    infos = {}
    phases = raw.get("phases")
    for name, phase in (phases.items() if isinstance(phases, dict) else ()):
        phase = phase if isinstance(phase, dict) else {}
        contact = phase.get("ground_contact")
        transcription = phase.get("transcription")
        nodes = _nodes(phase.get("nodes", 40))
        infos[name] = PhaseInfo(
            name=str(name), skeleton=skeleton, load=load,
            contact=_contact_bodies(contact),
            transcription=next(iter(transcription), "") if isinstance(transcription, dict) else "",
            n_nodes=nodes,
            s=tuple(float(x) for x in node_grid(nodes)) if nodes else (),
            edges_in=tuple(e.source for e in edges if e.target.rsplit(".", 1)[0] == name),
            edges_out=tuple(e.target for e in edges if e.source.rsplit(".", 1)[0] == name),
        )
    return infos


def _nodes(value: Any) -> int:
    """A phase's node count if it is valid (else 0: the model reports it), e.g. not 2**63."""
    from typing import Annotated

    from pydantic import TypeAdapter

    from motionspec.spec.models import PhaseSpec

    try:
        return TypeAdapter(Annotated[int, PhaseSpec.model_fields["nodes"]]).validate_python(value)
    except ValidationError:
        return 0


def _check_terms(raw_phases: Any, task_model: type[BaseModel], skeleton: "Skeleton", add, fail, infos: dict, *,
                 has_load: bool) -> None:
    if not isinstance(raw_phases, dict):
        return
    for key in ("costs", "constraints"):
        models = _entry_models(task_model, key)
        for phase_name, phase in raw_phases.items():
            entries = phase.get(key) if isinstance(phase, dict) else None
            if not isinstance(entries, list):
                continue
            for i, entry in enumerate(entries):
                name = entry.get("name") if isinstance(entry, dict) else None
                model = models.get(name) if isinstance(name, str) else None  # a list or mapping is a schema error
                term = _valid(model, entry) if model is not None else None
                if term is None:
                    continue
                base = ("phases", phase_name, key, i)
                if term.enabled and not has_load and getattr(term.plugin_class, "needs_load", False):
                    add(base, f"{term.name} needs a held load, but the spec has no 'load:' section",
                        "add a top-level 'load:' section (mass, depth, width, height) or remove this term")
                _check_one(term, infos[phase_name], base, add, fail)


def _check_one(term, phase, base: PathKey, add, fail) -> None:
    """The plugin's own ``check``; an exception in it is the plugin's failure (exit 4), not the spec's."""
    from motionspec.registry.plugin import check_term

    try:
        issues = check_term(term.plugin(), phase)
    except Exception as exc:  # noqa: BLE001 - a plugin's check must not crash 'motionspec check'
        fail(base, f"{term.plugin_class.kind} plugin {term.name!r} (term {term.key!r}, phase {phase.name!r}) "
                   f"raised {type(exc).__name__} in check(): {exc}",
             "this is a bug in the plugin, not in your spec; report it to its authors (or disable the term: "
             "'enabled: false')")
        return
    for issue in issues:
        add((*base, "params", *issue.path), issue.message, issue.hint)


def _contact_bodies(contact: Any) -> tuple[str, ...]:
    """The body names of a raw ``ground_contact`` section (a list, or a mapping with ``bodies:``)."""
    if isinstance(contact, dict):
        contact = contact.get("bodies")
    if isinstance(contact, dict):
        return tuple(str(b) for b in contact)
    if isinstance(contact, list):
        return tuple(str(b) for b in contact)
    return ()


def _planar(skeleton: "Skeleton") -> bool:
    """Whether the floating base spans only the sagittal wrench (fx, fz, my), as ``ContactModel.planar``."""
    from motionspec.dynamics.contact import is_sagittal, spanned_components

    return is_sagittal(spanned_components(skeleton))


def _check_contacts(raw_phases: Any, skeleton: "Skeleton", add) -> None:
    """Every ``ground_contact`` body is a contact body of one of the skeleton's feet, with a support."""
    if not isinstance(raw_phases, dict):
        return
    allowed = [b for b in skeleton.roles.contact_bodies if skeleton.roles.support_of(b)]
    for name, phase in raw_phases.items():
        contact = phase.get("ground_contact") if isinstance(phase, dict) else None
        if contact and not skeleton.floating_dofs:
            add(("phases", name, "ground_contact"), f"skeleton {skeleton.name!r} has no floating base: it is fixed "
                "to the world, which carries it, so there is no ground reaction to give to its feet",
                "remove 'ground_contact' (or use a floating-base preset such as sagittal-14dof)")
            continue
        if isinstance(contact, dict) and contact.get("no_slip") is not None and not _planar(skeleton):
            add(("phases", name, "ground_contact", "no_slip"), f"'no_slip' holds the support points of sagittal "
                f"models only; skeleton {skeleton.name!r} moves in 3D", "remove 'no_slip' (foot_contact still holds "
                "the targets' positions at the nodes), or use a sagittal preset such as sagittal-14dof")
        path = ("phases", name, "ground_contact") + (("bodies",) if isinstance(contact, dict) else ())
        for body in _contact_bodies(contact):
            if body in allowed:
                continue
            if body in skeleton.bodies:
                add((*path, body), f"body {body!r} is not a contact body of the skeleton's feet",
                    f"contact bodies: {', '.join(allowed) or 'none (this skeleton declares no feet)'}")
            else:
                add((*path, body), f"unknown body {body!r}", did_you_mean(body, allowed, "contact-body name"))


def _check_graph(raw: dict, add) -> None:
    from motionspec.spec.models import EdgeSpec, TimelineEntry

    phases = list(raw["phases"]) if isinstance(raw.get("phases"), dict) else None
    graph = raw.get("graph")
    if phases is None or not isinstance(graph, dict):
        return
    for i, raw_edge in enumerate(_list(graph.get("edges"))):
        edge = _valid(EdgeSpec, raw_edge)
        if edge is None:
            continue
        for key, end in (("from", edge.source), ("to", edge.target)):
            phase = end.rsplit(".", 1)[0]
            if phase not in phases:
                add(("graph", "edges", i, key), f"edge refers to unknown phase {phase!r}", did_you_mean(phase, phases, "phase"))
    for i, item in enumerate(_list(graph.get("timeline"))):
        entry = _valid(TimelineEntry, {"phase": item} if isinstance(item, str) else item)
        if entry is not None and entry.phase not in phases:
            add(("graph", "timeline", i), f"timeline names unknown phase {entry.phase!r}", did_you_mean(entry.phase, phases, "phase"))


def _check_ergonomics(raw: dict, add) -> None:
    """The phases named as lifts by ``ergonomics.niosh.phases`` exist."""
    phases = list(raw["phases"]) if isinstance(raw.get("phases"), dict) else None
    ergonomics = raw.get("ergonomics")
    niosh = ergonomics.get("niosh") if isinstance(ergonomics, dict) else None
    if phases is None or not isinstance(niosh, dict):
        return
    for i, name in enumerate(_list(niosh.get("phases"))):
        if isinstance(name, str) and name not in phases:
            add(("ergonomics", "niosh", "phases", i), f"ergonomics names unknown phase {name!r}",
                did_you_mean(name, phases, "phase"))


def _check_strategy(raw: dict, add, where) -> None:
    """Combinations of the solve strategy and the phases' objectives that are not implemented."""
    solve = raw.get("solve")
    if not isinstance(solve, dict) or solve.get("strategy") != "simultaneous":
        return
    for name, path in _anchored_phases(raw):
        at = where((*path, "weighted_sum", "normalize"))
        add(("solve", "strategy"),
            f"the simultaneous strategy does not support anchor normalization, which phase {name!r} uses "
            f"({at}): the anchors are single-phase solves",
            "use 'strategy: sequential' (or 'auto', the default), or give the scales yourself: 'normalize: {<term>: "
            "<scale>, ...}' (max - min of each term in 'anchors' of a sequential run's summary.json: the same "
            "optimum)")


def _anchored_phases(raw: dict):
    """(phase name, path of the objective it uses) of every phase whose objective -- its own, else the task's, as
    ``TaskSpec.objective_of`` reads them -- is a weighted sum with anchor normalization."""
    phases = raw.get("phases")
    if not isinstance(phases, dict):
        return
    for name, phase in phases.items():
        own = isinstance(phase, dict) and "objective" in phase
        path = ("phases", name, "objective") if own else ("objective",)
        objective = phase.get("objective") if own else raw.get("objective")
        weighted = objective.get("weighted_sum") if isinstance(objective, dict) else None
        if isinstance(weighted, dict) and weighted.get("normalize") == "anchor":
            yield name, path


def _check_multistart(raw: dict, add) -> None:
    """``solver.multistart`` with a task solved in one NLP (the simultaneous strategy): not implemented, refused
    rather than ignored.  'auto' resolves as ``SolveSpec.resolved``: simultaneous when edges join different
    phases and no phase uses anchor normalization."""
    from motionspec.spec.models import EdgeSpec

    solver = raw.get("solver")
    if not isinstance(solver, dict) or solver.get("multistart") is None:
        return
    solve = raw.get("solve") if isinstance(raw.get("solve"), dict) else {}
    strategy = solve.get("strategy", "auto")
    if strategy == "auto":
        graph = raw.get("graph") if isinstance(raw.get("graph"), dict) else {}
        edges = [_valid(EdgeSpec, e) for e in _list(graph.get("edges"))]
        between = any(e is not None and e.phases[0] != e.phases[1] for e in edges)
        anchors = any(True for _ in _anchored_phases(raw))
        strategy = "simultaneous" if between and not anchors else "sequential"
    if strategy == "simultaneous":
        add(("solver", "multistart"), "multistart applies to phases solved one at a time; this task is solved as "
            "one NLP of all its phases (the simultaneous strategy)",
            "remove 'multistart', or set 'solve: {strategy: sequential}'")

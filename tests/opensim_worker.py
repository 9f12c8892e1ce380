"""OpenSim's side of tests/test_export_opensim.py, run in its own process: ``python opensim_worker.py REQUEST RESPONSE``.

OpenSim 4.6's wheel bundles CasADi 3.7 as ``libcasadi.so.3.7``, the soname of the ``casadi`` wheel's own
library: a process loads one of the two, so the second package to be imported fails (undefined symbols).
motionspec imports casadi, so OpenSim runs here, in a process that imports only opensim and numpy.

REQUEST is JSON ``{"task": ..., ...}``; the answer is written as JSON to RESPONSE:

* ``read_mot``: ``path`` -> labels, times, columns, the ``inDegrees`` metadata (``TimeSeriesTable``);
* ``read_sto``: ``path`` -> labels and columns (``Storage``);
* ``inverse_dynamics``: ``model``, ``states`` (each ``time`` and per coordinate ``[q, qd, qdd]``), optional
  ``external`` (``sto`` and, per force, prefix and body) -> the coordinates and each state's generalized
  forces by coordinate (``InverseDynamicsSolver``);
* ``read_external_loads``: ``path`` -> the data file and each force's body, frames, identifiers and data
  source (``ExternalLoads``);
* ``id_tool``: ``model``, ``mot``, ``start``, ``end``, ``results`` (a folder), and either ``external_loads`` (an
  ExternalLoads file) or ``sto`` and ``bodies`` (prefix -> body) to build one -> the moment columns of
  OpenSim's ``InverseDynamicsTool`` run on the files.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import opensim as osim


def read_mot(request):
    table = osim.TimeSeriesTable(request["path"])
    labels = list(table.getColumnLabels())
    return {"labels": labels, "time": list(table.getIndependentColumn()),
            "columns": {name: table.getDependentColumn(name).to_numpy().tolist() for name in labels},
            "inDegrees": table.getTableMetaDataAsString("inDegrees")}


def read_sto(request):
    storage = osim.Storage(request["path"])
    array = storage.getColumnLabels()
    labels = [array.get(i) for i in range(array.getSize())]
    columns = {}
    for name in labels[1:]:
        values = osim.ArrayDouble()
        storage.getDataColumn(name, values)
        columns[name] = [values.get(i) for i in range(values.getSize())]
    return {"labels": labels, "size": storage.getSize(), "columns": columns}


def _external_forces(external):
    storage = osim.Storage(external["sto"])
    forces = []
    for prefix, body in external["bodies"].items():
        force = osim.ExternalForce(storage, f"{prefix}ground_force_v", f"{prefix}ground_force_p",
                                   f"{prefix}ground_torque_", body, "ground", "ground")
        force.setName(f"ground_{prefix}{body}")
        forces.append(force)
    return storage, forces


def inverse_dynamics(request):
    model = osim.Model(request["model"])
    keep = None
    if request.get("external"):
        keep, forces = _external_forces(request["external"])
        for force in forces:
            model.addForce(force)
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    names = [coordinates.get(i).getName() for i in range(coordinates.getSize())]
    for i, name in enumerate(names):  # tag each speed to find its place in the state's U vector
        coordinates.get(name).setSpeedValue(state, i + 1.0)
    u = state.getU()
    order = [names[int(round(u.get(k))) - 1] for k in range(u.size())]
    solver = osim.InverseDynamicsSolver(model)
    out = []
    for s in request["states"]:
        state.setTime(float(s["time"]))
        for name in names:
            q, qd, _ = s["values"][name]
            coordinates.get(name).setValue(state, q, False)
            coordinates.get(name).setSpeedValue(state, qd)
        model.realizeVelocity(state)
        udot = osim.Vector(len(order), 0.0)
        for k, name in enumerate(order):
            udot.set(k, s["values"][name][2])
        tau = solver.solve(state, udot)
        out.append({name: tau.get(k) for k, name in enumerate(order)})
    del keep
    return {"coordinates": names, "tau": out}


def read_external_loads(request):
    """An ExternalLoads file as OpenSim reads it: its data file and, per force, body, frames and identifiers."""
    loads = osim.ExternalLoads(request["path"], True)
    forces = {}
    for i in range(loads.getSize()):
        force = loads.get(i)
        forces[force.getName()] = {
            "body": force.get_applied_to_body(), "force_in": force.get_force_expressed_in_body(),
            "point_in": force.get_point_expressed_in_body(), "force": force.get_force_identifier(),
            "point": force.get_point_identifier(), "torque": force.get_torque_identifier(),
            "source": force.get_data_source_name()}
    return {"datafile": loads.getDataFileName(), "forces": forces}


def id_tool(request):
    """InverseDynamicsTool on the files; the external loads from ``external_loads`` (an ExternalLoads file as
    given) or, without it, built here from ``sto`` and ``bodies``."""
    if request.get("external_loads"):
        return _run_id_tool(request, request["external_loads"])
    loads = osim.ExternalLoads()
    for prefix, body in request["bodies"].items():
        force = osim.ExternalForce()
        force.setName(f"ground_{prefix}{body}")
        force.set_applied_to_body(body)
        force.set_force_expressed_in_body("ground")
        force.set_point_expressed_in_body("ground")
        force.set_force_identifier(f"{prefix}ground_force_v")
        force.set_point_identifier(f"{prefix}ground_force_p")
        force.set_torque_identifier(f"{prefix}ground_torque_")
        loads.cloneAndAppend(force)
    loads.setDataFileName(request["sto"])
    loads_file = f"{request['results']}/external_loads.xml"
    loads.printToXML(loads_file)
    return _run_id_tool(request, loads_file)


def _run_id_tool(request, loads_file):
    tool = osim.InverseDynamicsTool()
    model = osim.Model(request["model"])  # kept referenced: the tool does not own it
    tool.setModel(model)
    tool.setCoordinatesFileName(request["mot"])
    tool.setExternalLoadsFileName(loads_file)
    tool.setLowpassCutoffFrequency(-1)  # a prediction is smooth: no filter
    tool.setStartTime(request["start"])
    tool.setEndTime(request["end"])
    tool.setResultsDir(request["results"])
    tool.setOutputGenForceFileName("id.sto")
    if not tool.run():
        raise RuntimeError("InverseDynamicsTool.run() returned false")
    result = osim.TimeSeriesTable(f"{request['results']}/id.sto")
    labels = list(result.getColumnLabels())
    return {"time": list(result.getIndependentColumn()),
            "columns": {name: result.getDependentColumn(name).to_numpy().tolist() for name in labels}}


TASKS = {"read_mot": read_mot, "read_sto": read_sto, "inverse_dynamics": inverse_dynamics, "id_tool": id_tool,
         "read_external_loads": read_external_loads}

if __name__ == "__main__":
    with open(sys.argv[1], encoding="utf-8") as fh:
        request = json.load(fh)
    answer = TASKS[request["task"]](request)
    with open(sys.argv[2], "w", encoding="utf-8") as fh:
        json.dump(answer, fh, default=lambda v: np.asarray(v).tolist())

"""What the FMI tests ask of fmpy, an independent FMI 2.0 importer (with its own CVode).

Usage: python fmpy_check.py COMMAND FMU [ARGS...]; prints one JSON object.

  validate FMU                       the problems fmpy.validate_fmu finds
  simulate FMU TYPE OUT [NAME=VALUE...]
                                     simulate_fmu as Co-Simulation ("cs") or Model Exchange
                                     under CVode ("me"), with the start values given, the
                                     recorded outputs and states written to the CSV OUT
  misuse FMU                         a bad call sequence through fmpy's low-level API: the
                                     status of each call and the messages the FMU logged
"""

import csv
import json
import sys

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu


def validate(fmu):
    return {"problems": [str(p) for p in validate_fmu(fmu)]}


def simulate(fmu, kind, out, *starts):
    md = fmpy.read_model_description(fmu)
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    start_values = {}
    for s in starts:
        name, value = s.split("=", 1)
        start_values[name] = float(value)
    opts = dict(
        start_values=start_values,
        output=names,
        output_interval=float(md.defaultExperiment.stepSize),
    )
    if kind == "cs":
        result = fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", **opts)
    else:
        result = fmpy.simulate_fmu(
            fmu,
            fmi_type="ModelExchange",
            solver="CVode",
            relative_tolerance=1e-10,
            **opts,
        )
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(result.dtype.names)
        for row in result:
            w.writerow([repr(float(x)) for x in row])
    return {"rows": len(result), "columns": list(result.dtype.names)}


def misuse(fmu):
    md = fmpy.read_model_description(fmu)
    unzipped = fmpy.extract(fmu)
    messages = []

    def logger(env, instance, status, category, message):
        messages.append(message.decode())

    calls = {}

    def call(name, f, *args):
        try:
            f(*args)
            calls[name] = 0
        except FMICallException as e:
            calls[name] = int(e.status)

    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="misuse",
    )
    # Before fmi2Instantiate there is no component: a null one.
    call("setReal before instantiation", slave.setReal, [0], [1.0])
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.fmi2.calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.fmi2.free)
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    call("getReal of a wrong value reference", slave.getReal, [10**6])
    call("doStep before initialization", slave.doStep, 0.0, 0.1)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    call("doStep from a wrong time", slave.doStep, 5.0, 0.1)
    call("doStep 0.5 s", slave.doStep, 0.0, 0.5)
    call("doStep 0.6 s", slave.doStep, 0.5, 0.6)
    # What the scheme records turns NaN after t = 1: reading it fails the FMU.
    recorded = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    call("getReal of a value that is NaN", slave.getReal, recorded)
    call("doStep after an error", slave.doStep, 1.1, 0.1)
    slave.freeInstance()
    return {"calls": calls, "messages": messages}


if __name__ == "__main__":
    command, args = sys.argv[1], sys.argv[2:]
    result = {"validate": validate, "simulate": simulate, "misuse": misuse}[command](*args)
    print(json.dumps(result))

# ves-fmu-readme-example: simulate VesEndoscope.fmu with fmpy (run from the repository root
# after `ves fmu build`; the test suite runs this file and checks that README.md shows it).
import os

from fmpy import simulate_fmu

fmu = os.environ.get("VES_FMU", "target/fmu/VesEndoscope.fmu")

# Default experiment (force-driven constant thrust), co-simulation:
result = simulate_fmu(fmu, fmi_type="CoSimulation",
                      output=["handle_force", "insertion_depth_actual", "tip_position[1]"])
print("final insertion depth %.4f m" % result["insertion_depth_actual"][-1])

# Motion-driven example scenario shipped in the FMU's resources, model exchange with CVode:
result = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode",
                      start_values={"scenario": "motion_insertion.toml",
                                    "use_scenario_program": True},
                      output=["handle_force", "contact_count"])
print("peak handle force %.3f N" % max(result["handle_force"]))

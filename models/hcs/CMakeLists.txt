# 0D homogeneous cooling of a granular gas: libmlfb_hcs (model, scene schema, the cooling-time fitting
# form hcs_inverse_cooling_time, verification case hcs_haff), libmlfb_hcs_program (the program on core's
# ModelProgram: run, schema, synth, and the campaign worker) and the thin main mlfb-hcs.
mlfb_add_library(mlfb_hcs
  SOURCES
    src/hcs.cpp
    src/hcs_closure_law.cpp
    src/hcs_scene.cpp
    src/hcs_verify.cpp
  LIBS mlfb_core mlfb_closures mlfb_closuredb SUNDIALS::cvode SUNDIALS::nvecserial nlohmann_json::nlohmann_json)
mlfb_add_library(mlfb_hcs_program SOURCES src/hcs_program.cpp LIBS mlfb_hcs mlfb_coupler_worker CLI11::CLI11)
mlfb_add_executable(mlfb-hcs SOURCES src/hcs_main.cpp LIBS mlfb_hcs_program WHOLE mlfb_hcs)
mlfb_schema_doc(mlfb-hcs docs/scene-hcs.md)

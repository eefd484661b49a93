mlfb_add_gtest(test_hcs SOURCES test_hcs.cpp LIBS mlfb_hcs WHOLE mlfb_hcs LABELS unit verification TIMEOUT 120)
# mlfb-hcs as a program, run in-process: run directories, synth, schema docs, the worker's scene path.
mlfb_add_gtest(test_hcs_program SOURCES test_hcs_program.cpp LIBS mlfb_hcs_program nlohmann_json::nlohmann_json
               WHOLE mlfb_hcs LABELS unit TIMEOUT 300)
target_compile_definitions(test_hcs_program PRIVATE MLFB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

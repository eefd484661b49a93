# DEM benchmark: the LIGGGHTS dense bed for mlfb (bench/dpm/run runs it and LIGGGHTS in turn).
mlfb_add_executable(dpm_dense_bed SOURCES dense_bed.cpp LIBS mlfb_dem CLI11::CLI11 nlohmann_json::nlohmann_json)

# libmlfb_closuredb: the closure database (one HDF5 file of tables and fitted forms with uncertainty,
# validity domain and lineage), weighted least-squares fitting with covariance, reproducible builds from
# a recipe, and the `mlfb closures build|verify|show|export` commands.
set(MLFB_CLOSUREDB_LIBS mlfb_core Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt
                        nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET mlfb_closures)
  list(APPEND MLFB_CLOSUREDB_LIBS mlfb_closures)
endif()
mlfb_add_library(mlfb_closuredb
  SOURCES
    src/commands.cpp
    src/csv.cpp
    src/database.cpp
    src/fit.cpp
    src/forms.cpp
    src/lock.cpp
    src/record.cpp
    src/recipe.cpp
    src/store.cpp
    src/verify_cases.cpp
  LIBS ${MLFB_CLOSUREDB_LIBS})
if(NOT TARGET mlfb_closures)
  # The closure-law registry is header-only (mlfb/closures/law.hpp); the forms this library fits are
  # registered here, so the database works before the law library is built.
  target_include_directories(mlfb_closuredb PUBLIC ${CMAKE_SOURCE_DIR}/models/closures/include)
endif()

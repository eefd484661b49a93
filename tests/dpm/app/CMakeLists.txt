# mlfb-dpm program tests: observables against analytic cases (unit), the program end to end on a tiny
# scene (run directory, summary keys, bitwise restart, bad-input errors) and the campaign sweep.
if(NOT TARGET mlfb_dpm)
  return()
endif()
mlfb_add_gtest(test_dpm_observables SOURCES test_dpm_observables.cpp LIBS mlfb_dpm mlfb_piv LABELS unit)
mlfb_add_gtest(test_dpm_program SOURCES test_dpm_program.cpp LIBS mlfb_dpm mlfb_core WHOLE mlfb_dpm_gas mlfb_dem
               mlfb_closures LABELS unit TIMEOUT 300)

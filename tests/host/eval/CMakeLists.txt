# Evaluation: correction / tracking / report units, and `dpga eval` end to end through the real
# binary (DPGA_BIN) on a tiny 2-step checkpoint.
if(TARGET dpga_eval)
  dpga_host_gtest(NAME eval_test_eval SOURCES test_eval.cpp LIBS dpga_eval dpga_quant)
  if(TARGET dpga)
    add_dependencies(eval_test_eval dpga)
    set_tests_properties(eval_test_eval PROPERTIES
      ENVIRONMENT "DPGA_ROOT=${DPGA_ROOT};OMP_WAIT_POLICY=passive;DPGA_BIN=$<TARGET_FILE:dpga>")
  endif()
endif()

# The M7 goal (issue 4): model + code fit an STM32H743-class part's 2 MiB of flash. Sums the
# ELF's flash-resident sections (.text holds code, rodata and the bundled model; .ARM.exidx,
# .init_array; .data's load image) and fails above LIMIT. The emulated board has 4 MiB, so
# nothing else would notice: the bench ELF grew 10 KB past 2 MiB between sessions 3 and 8. A build
# configured with another DPGA_BENCH_MODEL checks that model (the int16-U-Net blob does not fit).
# cmake -DSIZE=arm-none-eabi-size -DELF=firmware.elf -DLIMIT=2097152 -P flash_budget.cmake
execute_process(COMMAND ${SIZE} -A ${ELF} OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "flash budget: '${SIZE} -A ${ELF}' failed: ${err}")
endif()
set(total 0)
foreach(section text ARM.exidx init_array data)
  string(REPLACE "." "\\." pattern "${section}")
  if(out MATCHES "\n\\.${pattern} +([0-9]+)")
    math(EXPR total "${total} + ${CMAKE_MATCH_1}")
  endif()
endforeach()
if(total EQUAL 0)
  message(FATAL_ERROR "flash budget: no flash sections found in ${ELF}")
endif()
math(EXPR spare "${LIMIT} - ${total}")
if(spare LESS 0)
  math(EXPR over "${total} - ${LIMIT}")
  message(FATAL_ERROR "flash budget: ${ELF} needs ${total} bytes of flash, ${over} over the ${LIMIT} limit")
endif()
message(STATUS "flash budget: ${total} of ${LIMIT} bytes (${spare} spare)")

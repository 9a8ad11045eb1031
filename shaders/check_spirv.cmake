# SPDX-License-Identifier: MIT
# Fails the build when glslangValidator did not actually write a SPIR-V module to SPV.
if(NOT EXISTS "${SPV}")
  message(FATAL_ERROR "SPIR-V output missing: ${SPV}")
endif()
file(SIZE "${SPV}" size)
file(READ "${SPV}" magic LIMIT 4 HEX)
if(size LESS 20 OR NOT magic STREQUAL "03022307")
  message(FATAL_ERROR "not a SPIR-V module: ${SPV}")
endif()

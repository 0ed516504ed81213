# SPDX-License-Identifier: Apache-2.0
# Python evaluation tools (need /usr/bin/python3 with numpy, matplotlib):
# copied into ${CMAKE_BINARY_DIR}/bin next to upright-replay, which they find
# there. They also run from the source tree (they then look for
# build/host/bin/upright-replay, or take --replay PATH).
set(_bin ${CMAKE_BINARY_DIR}/bin)
set(_outs)
foreach(f broadeval.py upright-eval upright-plot)
  add_custom_command(OUTPUT ${_bin}/${f}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_bin}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${_bin}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND _outs ${_bin}/${f})
endforeach()
add_custom_target(upright-eval-tools ALL DEPENDS ${_outs})

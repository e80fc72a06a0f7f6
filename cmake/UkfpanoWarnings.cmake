# Per-target warnings: no global flags (see DEVELOPERS.md).
function(ukfpano_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(UKFPANO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

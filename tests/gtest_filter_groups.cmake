# Included by the ctest files that tests/CMakeLists.txt writes: gives the discovered tests of
# one program that match a GoogleTest filter their labels, so that one discovery per program
# serves all of its label groups.

# ukfpano_gtest_glob_regex(OUT glob): the regex of one filter pattern ('*' any string, '?' any
# character, the rest literal), anchored at both ends.
function(ukfpano_gtest_glob_regex out glob)
  string(REGEX REPLACE "([][.+^$(){}|\\\\])" "\\\\\\1" regex "${glob}")
  string(REPLACE "*" ".*" regex "${regex}")
  string(REPLACE "?" "." regex "${regex}")
  set(${out} "^${regex}$" PARENT_SCOPE)
endfunction()

# ukfpano_gtest_matches(OUT name patterns): whether NAME matches one of the ':'-separated
# PATTERNS.
function(ukfpano_gtest_matches out name patterns)
  string(REPLACE ":" ";" patterns "${patterns}")
  foreach(glob IN LISTS patterns)
    ukfpano_gtest_glob_regex(regex "${glob}")
    if(name MATCHES "${regex}")
      set(${out} TRUE PARENT_SCOPE)
      return()
    endif()
  endforeach()
  set(${out} FALSE PARENT_SCOPE)
endfunction()

# ukfpano_label_group(tests filter labels): the tests that FILTER selects, as --gtest_filter
# would ("POSITIVE[-NEGATIVE]", an empty positive part meaning '*'), get LABELS.
function(ukfpano_label_group tests filter labels)
  string(FIND "${filter}" "-" dash)
  if(dash EQUAL -1)
    set(positive "${filter}")
    set(negative "")
  else()
    string(SUBSTRING "${filter}" 0 ${dash} positive)
    math(EXPR after "${dash} + 1")
    string(SUBSTRING "${filter}" ${after} -1 negative)
  endif()
  if(positive STREQUAL "")
    set(positive "*")
  endif()
  foreach(t IN LISTS tests)
    ukfpano_gtest_matches(in "${t}" "${positive}")
    if(in AND NOT negative STREQUAL "")
      ukfpano_gtest_matches(out "${t}" "${negative}")
      if(out)
        set(in FALSE)
      endif()
    endif()
    if(in)
      set_tests_properties("${t}" PROPERTIES LABELS "${labels}")
      # A clean build has no timings from earlier runs (Testing/Temporary/CTestCostData.txt),
      # so ctest would start tests in the order they are defined and a slow one picked up last
      # would run alone on the CI's two cores; slow ones first packs them.
      list(FIND labels slow slow_index)  # ctest runs this without the policies of IN_LIST
      if(NOT slow_index EQUAL -1)
        set_tests_properties("${t}" PROPERTIES COST 100)
      endif()
    endif()
  endforeach()
endfunction()

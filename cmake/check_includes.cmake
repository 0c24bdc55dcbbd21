# Checks every `#include "<folder>/..."` in the library folders against the dependency table of
# docs/architecture.md, so that the document and the code cannot disagree.
#
#   cmake -DSOURCE_DIR=<repository> [-DDOC=<markdown file>] -P cmake/check_includes.cmake
#
# The table is the first Markdown table after the line containing "<!-- include-rules -->" in DOC
# (default: SOURCE_DIR/docs/architecture.md): one row per folder, the folder in the first column
# and the folders it may include in the second, each in backticks (`core`, `storage`); "none" (or
# no backticked name) means none of ours. A folder may always include its own headers.
#
# Every folder named in the table is scanned (its *.h and *.cc, not recursively). An include of a
# folder of the table that the including folder may not use fails, naming the file, the include
# and the forbidden arrow. Includes of anything else (system headers in <>, generated files) are
# not checked. Exit status: 0 when every include follows the table, non-zero otherwise (also when
# the table is missing or names a folder that does not exist).

cmake_minimum_required(VERSION 3.25)

if(NOT DEFINED SOURCE_DIR)
  message(FATAL_ERROR "check_includes: pass -DSOURCE_DIR=<repository>")
endif()
if(NOT DEFINED DOC)
  set(DOC "${SOURCE_DIR}/docs/architecture.md")
endif()
if(NOT EXISTS "${DOC}")
  message(FATAL_ERROR "check_includes: no document at ${DOC}")
endif()

# ---- The table -----------------------------------------------------------------------------------
file(STRINGS "${DOC}" doc_lines)
set(in_table FALSE)
set(seen_marker FALSE)
set(folders "")
foreach(line IN LISTS doc_lines)
  if(NOT seen_marker)
    if(line MATCHES "<!-- include-rules -->")
      set(seen_marker TRUE)
    endif()
    continue()
  endif()
  if(line MATCHES "^[ \t]*\\|")
    set(in_table TRUE)
    # Cells: split on '|' (the line starts and ends with one).
    string(REGEX REPLACE "^[ \t]*\\|" "" row "${line}")
    string(REGEX REPLACE "\\|[ \t]*$" "" row "${row}")
    string(REPLACE "|" ";" cells "${row}")
    list(LENGTH cells cell_count)
    if(cell_count LESS 2)
      continue()
    endif()
    list(GET cells 0 first)
    list(GET cells 1 second)
    if(first MATCHES "^[ \t:-]*$")  # the separator row
      continue()
    endif()
    if(NOT first MATCHES "`([a-z_]+)`")  # the header row
      continue()
    endif()
    set(folder "${CMAKE_MATCH_1}")
    string(REGEX MATCHALL "`[a-z_]+`" allowed "${second}")
    string(REPLACE "`" "" allowed "${allowed}")
    list(APPEND folders "${folder}")
    set(allowed_${folder} "${allowed}")
  elseif(in_table)
    break()
  endif()
endforeach()

if(NOT seen_marker)
  message(FATAL_ERROR "check_includes: ${DOC} has no line with <!-- include-rules --> before the dependency table")
endif()
list(LENGTH folders folder_count)
if(folder_count EQUAL 0)
  message(FATAL_ERROR "check_includes: no dependency table after <!-- include-rules --> in ${DOC}")
endif()
foreach(folder IN LISTS folders)
  if(NOT IS_DIRECTORY "${SOURCE_DIR}/${folder}")
    message(FATAL_ERROR "check_includes: the table in ${DOC} names `${folder}`, which is not a folder of ${SOURCE_DIR}")
  endif()
  foreach(target IN LISTS allowed_${folder})
    if(NOT target IN_LIST folders)
      message(FATAL_ERROR "check_includes: the table in ${DOC} lets `${folder}` use `${target}`, which has no row of its own")
    endif()
  endforeach()
endforeach()

# ---- The includes --------------------------------------------------------------------------------
set(violations 0)
set(checked 0)
foreach(folder IN LISTS folders)
  file(GLOB sources RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/${folder}/*.h" "${SOURCE_DIR}/${folder}/*.cc")
  list(SORT sources)
  foreach(source IN LISTS sources)
    file(STRINGS "${SOURCE_DIR}/${source}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"[a-z_]+/")
    foreach(include IN LISTS includes)
      string(REGEX MATCH "\"([a-z_]+)/[^\"]*\"" quoted "${include}")
      set(target "${CMAKE_MATCH_1}")
      math(EXPR checked "${checked} + 1")
      if(target STREQUAL folder OR NOT target IN_LIST folders)
        continue()
      endif()
      if(NOT target IN_LIST allowed_${folder})
        string(REPLACE ";" ", " may "${allowed_${folder}}")
        if(may STREQUAL "")
          set(may "none of ours")
        endif()
        message(NOTICE "${source}: #include ${quoted}: the arrow ${folder} -> ${target} is not in the dependency table of ${DOC} (${folder} may include: ${may})")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()

if(violations GREATER 0)
  message(FATAL_ERROR "check_includes: ${violations} include(s) against the dependency table")
endif()
message(STATUS "check_includes: ${checked} project includes in ${folder_count} folders follow the dependency table of ${DOC}")

# Checks the direction of dependency between the toolkit's folders by the
# headers each one includes (the layout table of README.md):
#   lib/ ilc::core   includes only ilc/core/
#   lib/ ilc::io     includes ilc/core/ and ilc/io/
#   lib/ ilc::plot   includes ilc/core/, ilc/io/ and ilc/plot/
#   robot/           includes lib's core and io, never ilc/plot/
#   design/          includes lib/ and itself, never robot/, identification/, studies/
#   identification/  includes lib/ and itself, never robot/, design/, studies/
#   studies/         anything but apps/
#   python/          anything but apps/ (the bindings of `import ilc`)
# and no library includes a header of apps/ (cli_checks.h, commands.h).
#   cmake -DROOT=<source folder> -P CheckLayering.cmake
# Prints every offending line as path:line: include, and fails if any.
if(NOT ROOT)
  message(FATAL_ERROR "CheckLayering: pass -DROOT=<source folder>")
endif()

set(violations 0)

# check_folder(<folder relative to ROOT> <allowed regex> <what the rule says>)
function(check_folder folder allowed rule)
  file(GLOB_RECURSE files "${ROOT}/${folder}/*.h" "${ROOT}/${folder}/*.cpp")
  foreach(file ${files})
    file(RELATIVE_PATH rel "${ROOT}" "${file}")
    set(number 0)
    file(STRINGS "${file}" all_lines)
    foreach(line ${all_lines})
      math(EXPR number "${number} + 1")
      if(line MATCHES "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\"")
        set(header "${CMAKE_MATCH_1}")
        set(bad FALSE)
        if(header MATCHES "^ilc/" AND NOT header MATCHES "${allowed}")
          set(bad TRUE)
        endif()
        if(header MATCHES "(^|/)apps/" OR header STREQUAL "cli_checks.h" OR header STREQUAL "commands.h")
          set(bad TRUE)
        endif()
        if(bad)
          message("${rel}:${number}: #include \"${header}\" (${rule})")
          math(EXPR count "${violations} + 1")
          set(violations ${count} PARENT_SCOPE)
          set(violations ${count})
        endif()
      endif()
    endforeach()
  endforeach()
endfunction()

set(core_modules "lib/include/ilc/core" "lib/src/core" "lib/src/lti" "lib/src/filter" "lib/src/trajectory")
set(io_modules "lib/include/ilc/io" "lib/src/io" "lib/src/config" "lib/src/log" "lib/src/learning_state")
set(plot_modules "lib/include/ilc/plot" "lib/src/plot")
foreach(folder ${core_modules})
  check_folder(${folder} "^ilc/core/" "ilc::core includes only ilc/core/")
endforeach()
foreach(folder ${io_modules})
  check_folder(${folder} "^ilc/(core|io)/" "ilc::io includes only ilc/core/ and ilc/io/")
endforeach()
foreach(folder ${plot_modules})
  check_folder(${folder} "^ilc/(core|io|plot)/" "ilc::plot includes only lib/")
endforeach()
check_folder(robot "^ilc/(core|io|robot)/" "robot/ draws nothing and knows no law or estimator")
check_folder(design "^ilc/(core|io|plot|design)/" "design/ never includes robot/, identification/ or studies/")
check_folder(identification "^ilc/(core|io|plot|identification)/"
  "identification/ never includes robot/, design/ or studies/")
check_folder(studies "^ilc/" "studies/ never includes apps/")
check_folder(python "^ilc/" "python/ binds the libraries and studies/, never apps/")

if(violations GREATER 0)
  message(FATAL_ERROR "CheckLayering: ${violations} include(s) against the direction of dependency")
endif()
message(STATUS "CheckLayering: every include follows the direction of dependency")

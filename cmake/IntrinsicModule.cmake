# intrinsic_add_module(NAME <name> SOURCES ... [DEPENDS <module>...] [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
#
# Creates the library target intrinsic_<name> (alias Intrinsic::<name>) from lib/<name>/,
# linked only against the modules it names in DEPENDS. The declared dependencies are also
# written to a file that the layering test reads, so that an include of a module that is not
# a declared dependency fails the test suite.
set(INTRINSIC_MODULES "" CACHE INTERNAL "libintrinsic modules in dependency order")

function(intrinsic_add_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;DEPENDS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(target intrinsic_${M_NAME})
  add_library(${target} ${M_SOURCES})
  add_library(Intrinsic::${M_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME} OUTPUT_NAME intrinsic_${M_NAME})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set(deps "")
  foreach(dep IN LISTS M_DEPENDS)
    list(APPEND deps intrinsic_${dep})
  endforeach()
  target_link_libraries(${target} PUBLIC ${deps} ${M_PUBLIC_LIBS} PRIVATE ${M_PRIVATE_LIBS})
  intrinsic_set_warnings(${target})
  set(INTRINSIC_MODULES ${INTRINSIC_MODULES} ${M_NAME} CACHE INTERNAL "")
  set(INTRINSIC_DEPENDS_${M_NAME} ${M_DEPENDS} CACHE INTERNAL "")
endfunction()

function(intrinsic_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion)
  if(INTRINSIC_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(INTRINSIC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(INTRINSIC_NATIVE)
  add_compile_options(-march=native)
endif()

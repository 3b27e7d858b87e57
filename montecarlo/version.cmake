# Writes the version header with the current git commit, at build time (not
# only at configure time), and only when it changed so nothing rebuilds needlessly.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE PFMC_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT PFMC_GIT_COMMIT)
  set(PFMC_GIT_COMMIT "unknown")
endif()
execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE PFMC_DIRTY OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(PFMC_DIRTY)
  string(APPEND PFMC_GIT_COMMIT "-dirty")
endif()
# The model hash: every tracked source file under core/ and montecarlo/ (but
# this version machinery) and the top-level CMakeLists.txt (the compiler
# flags), in sorted order, names included. It is conservative: a change that
# leaves results alone still changes it. Without git, every file there counts.
execute_process(COMMAND git ls-files core montecarlo CMakeLists.txt WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE PFMC_MODEL_FILES OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE PFMC_LS_FAILED ERROR_QUIET)
if(PFMC_LS_FAILED OR NOT PFMC_MODEL_FILES)
  file(GLOB_RECURSE PFMC_MODEL_FILES RELATIVE ${SRC} ${SRC}/core/* ${SRC}/montecarlo/*)
  list(APPEND PFMC_MODEL_FILES CMakeLists.txt)
else()
  string(REPLACE "\n" ";" PFMC_MODEL_FILES "${PFMC_MODEL_FILES}")
endif()
list(FILTER PFMC_MODEL_FILES EXCLUDE REGEX "version\\.(cmake|hpp\\.in)$")
list(SORT PFMC_MODEL_FILES)
set(PFMC_MODEL_TEXT "")
foreach(f IN LISTS PFMC_MODEL_FILES)
  if(EXISTS ${SRC}/${f})  # tracked but deleted in the working tree: hashed by its name alone
    file(READ ${SRC}/${f} PFMC_FILE_TEXT)
  else()
    set(PFMC_FILE_TEXT "")
  endif()
  string(APPEND PFMC_MODEL_TEXT "${f}\n${PFMC_FILE_TEXT}")
endforeach()
string(SHA256 PFMC_MODEL_HASH "${PFMC_MODEL_TEXT}")
string(SUBSTRING ${PFMC_MODEL_HASH} 0 16 PFMC_MODEL_HASH)
configure_file(${IN} ${OUT}.tmp @ONLY)
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)

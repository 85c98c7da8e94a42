# The web page of tcpcal-server (README, "The web page"): plain HTML, CSS and
# JavaScript written by the project, no framework and nothing fetched from
# the internet. The files are embedded into the binary at build time
# (embed.cmake turns them into web_assets.cc), so that the server needs no
# install folder; tcpcal::web gives them to the HTTP front end by path.
set(TCPCAL_WEB_FILES
  index.html
  app.js
  style.css
)
set(TCPCAL_WEB_SOURCES)
foreach(file ${TCPCAL_WEB_FILES})
  list(APPEND TCPCAL_WEB_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${file})
endforeach()

add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          "-DFILES=${TCPCAL_WEB_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${TCPCAL_WEB_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the web page (${TCPCAL_WEB_FILES})"
  VERBATIM
)

add_library(tcpcal_web ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc assets.h)
add_library(tcpcal::web ALIAS tcpcal_web)
target_include_directories(tcpcal_web PUBLIC ${PROJECT_SOURCE_DIR})

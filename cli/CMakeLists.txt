# The offline tool. Every cli/*_command.cc is one subcommand that registers itself.
file(GLOB RADARPLACE_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(radarplace main.cc ablation_models.cc experiment_inputs.cc recipe_options.cc ${RADARPLACE_CLI_COMMANDS})
target_compile_options(radarplace PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(radarplace PRIVATE ${PROJECT_SOURCE_DIR})
# Link every offline module that exists.
foreach(lib radarplace_common radarplace_radar radarplace_sim radarplace_model radarplace_train
            radarplace_place radarplace_baseline radarplace_eval)
  if(TARGET ${lib})
    target_link_libraries(radarplace PRIVATE ${lib})
  endif()
endforeach()
install(TARGETS radarplace RUNTIME DESTINATION bin)

# Install rules for everything pfsd needs at run time besides its binaries (those are installed by
# service/CMakeLists.txt): the configuration, the QoS profiles and scenes, the systemd unit and the
# sysusers.d snippet for the `pfsd` user. docs/deployment.md lists where each file goes.
#
# Paths follow GNUInstallDirs, with its special cases for the configuration directory:
#   prefix /usr        -> /etc/pfsd            (not /usr/etc)
#   prefix /opt/<pkg>  -> /etc/opt/<pkg>/pfsd
#   any other prefix   -> <prefix>/etc/pfsd    (so the default /usr/local gives /usr/local/etc/pfsd)
# The binaries have the configure-time data directory compiled in (PFS_INSTALL_DATADIR), and the
# unit names the configure-time paths, so choose the prefix when configuring
# (-DCMAKE_INSTALL_PREFIX=/usr) and stage with DESTDIR, not with `cmake --install --prefix`.
if(NOT PFS_BUILD_SERVICE)
  return()
endif()

# Full paths, as the binaries and the unit see them after installation.
set(PFSD_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/pfsd")
set(PFSD_CONFIG_FILE "${PFSD_CONFIG_DIR}/pfsd.yaml")
set(PFSD_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/pfsd")
set(PFSD_BINDIR "${CMAKE_INSTALL_FULL_BINDIR}")
set(PFSD_DOC_DIR "${CMAKE_INSTALL_FULL_DOCDIR}")

# Install destinations: relative to the prefix wherever GNUInstallDirs keeps the path inside it,
# so `cmake --install --prefix` relocates all files alike; the configuration directory is
# absolute only when GNUInstallDirs moved it out of the prefix (/usr -> /etc).
cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${CMAKE_INSTALL_FULL_SYSCONFDIR}" NORMALIZE
           pfsd_sysconf_in_prefix)
if(pfsd_sysconf_in_prefix AND NOT IS_ABSOLUTE "${CMAKE_INSTALL_SYSCONFDIR}")
  set(pfsd_config_dest_code "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}/pfsd")
else()
  set(pfsd_config_dest_code "${PFSD_CONFIG_DIR}")
endif()
# systemd looks for units and sysusers.d snippets under /usr/lib and /usr/local/lib (and /etc).
set(pfsd_unit_dest "lib/systemd/system")
set(pfsd_sysusers_dest "lib/sysusers.d")
set(pfsd_data_dest "${CMAKE_INSTALL_DATADIR}/pfsd")

# The unit with this build's paths; systemd/pfsd.service.in is the template.
configure_file(${PROJECT_SOURCE_DIR}/systemd/pfsd.service.in
               ${PROJECT_BINARY_DIR}/systemd/pfsd.service @ONLY)

configure_file(${PROJECT_SOURCE_DIR}/systemd/pfsd-radio.service.in
               ${PROJECT_BINARY_DIR}/systemd/pfsd-radio.service @ONLY)

install(FILES ${PROJECT_BINARY_DIR}/systemd/pfsd.service
              ${PROJECT_BINARY_DIR}/systemd/pfsd-radio.service DESTINATION ${pfsd_unit_dest})
install(FILES ${PROJECT_SOURCE_DIR}/systemd/pfsd.sysusers DESTINATION ${pfsd_sysusers_dest}
        RENAME pfsd.conf)
# The socket buffer caps pfsd's image input needs (a unit cannot raise them: they are global).
install(FILES ${PROJECT_SOURCE_DIR}/systemd/pfsd-sysctl.conf DESTINATION lib/sysctl.d
        RENAME 60-pfsd.conf)

# QoS profiles and scenes where the binaries look for them (PFS_INSTALL_DATADIR), plus the
# shipped defaults as a reference copy that an upgrade may overwrite.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/qos ${PROJECT_SOURCE_DIR}/config/scenarios
        DESTINATION ${pfsd_data_dest})
install(FILES ${PROJECT_SOURCE_DIR}/config/pfsd.yaml DESTINATION ${pfsd_data_dest})
# The pages the unit's Documentation= points to.
install(FILES ${PROJECT_SOURCE_DIR}/docs/deployment.md ${PROJECT_SOURCE_DIR}/docs/configuration.md
              ${PROJECT_SOURCE_DIR}/docs/security.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The configuration an operator edits: installed when absent, never overwritten, so a reinstall
# or upgrade keeps the vehicle's settings (the new defaults are in the data directory above).
# file(INSTALL) adds DESTDIR itself; the existence check has to add it by hand.
install(CODE "
  set(pfsd_config_dir \"${pfsd_config_dest_code}\")
  if(EXISTS \"\$ENV{DESTDIR}\${pfsd_config_dir}/pfsd.yaml\")
    message(STATUS \"Kept (exists): \$ENV{DESTDIR}\${pfsd_config_dir}/pfsd.yaml\")
  else()
    file(INSTALL DESTINATION \"\${pfsd_config_dir}\" TYPE FILE
         FILES \"${PROJECT_SOURCE_DIR}/config/pfsd.yaml\")
  endif()
")

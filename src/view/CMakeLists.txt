# The browser viewer and the HTML evaluation report; page sources and pinned npm packages: web/.
mp_library(view SOURCES viewer.cpp view_job.cpp html_report.cpp detail/three_bundle.cpp DEPS mp::eval)

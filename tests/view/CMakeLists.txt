# The viewer writer and the HTML report; the browser check (browser_check.js) runs from the e2e
# test tests/e2e/view_e2e_test.cpp on folders the real CLI wrote.
mp_test(view SOURCES three_bundle_test.cpp viewer_test.cpp html_report_test.cpp DEPS mp::view)

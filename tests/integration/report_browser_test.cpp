// The run report in a real browser: `servo sim` writes DIR/report.html, headless Chromium (Debian's
// `chromium`) renders it, and the test checks what a user would see: a screenshot that is not
// blank, every section in the rendered DOM, no console message (the page has no script, so any
// message is an error or a refused fetch), and no network request made by the page (Chromium's net
// log). Chromium runs inside tools/netns_run (loopback only) with name resolution mapped to
// nowhere, so its own background requests cannot leave the machine either.
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "report/report.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSource = HDD_SOURCE_DIR;
const std::string kTools = std::string(HDD_BINARY_DIR) + "/tools";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Headless Chromium as the brief asks: no sandbox (root), no GPU, no QUIC, no first-run, no
// background networking, component updates or sync, a fresh profile; `what` is --screenshot=F or
// --dump-dom.
int chromium(const std::string& dir, const std::string& what, const std::string& tag,
             const std::string& url) {
  const std::string profile = dir + "/chromium_profile_" + tag;
  fs::remove_all(profile);
  return run(
      kSource +
      "/tools/netns_run timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run --disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir=" +
      profile +
      " --host-resolver-rules='MAP * ~NOTFOUND' --hide-scrollbars "
      "--window-size=1280,5000 --enable-logging=stderr --v=0 --log-net-log=" +
      dir + "/netlog_" + tag + ".json " + what + " '" + url + "' > " + dir + "/chromium_" + tag +
      ".out 2> " + dir + "/chromium_" + tag + ".err");
}

struct Pixels {
  unsigned width = 0, height = 0;
  std::vector<unsigned char> rgb;
};

Pixels decode_png(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  Pixels p;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return p;
  image.format = PNG_FORMAT_RGB;
  p.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, p.rgb.data(), 0, nullptr)) return {};
  p.width = image.width;
  p.height = image.height;
  return p;
}

// Requests the page made, from Chromium's net log: a request a page starts carries the page's
// origin as initiator ("null" for a file:// page); the browser's own carry "not an origin".
std::vector<std::string> page_requests(const std::string& netlog_path) {
  const nlohmann::json log = nlohmann::json::parse(slurp(netlog_path));
  int start_job = -1;
  for (const auto& [name, id] : log.at("constants").at("logEventTypes").items())
    if (name == "URL_REQUEST_START_JOB") start_job = id.get<int>();
  std::vector<std::string> urls;
  for (const auto& e : log.at("events")) {
    if (e.value("type", -2) != start_job || !e.contains("params") || !e["params"].contains("url"))
      continue;
    const std::string initiator = e["params"].value("initiator", "");
    if (initiator != "not an origin")
      urls.push_back(e["params"].value("url", "?") + " (initiator " + initiator + ")");
  }
  return urls;
}

// Console messages of the page itself. Chromium's own UI pages (sources under chrome://) log too,
// e.g. "Slow network is detected" from its omnibox resources on this closed network: they are not
// the report's.
std::string console_messages(const std::string& err_path) {
  std::istringstream in(slurp(err_path));
  std::string found;
  for (std::string line; std::getline(in, line);)
    if (line.find(":CONSOLE") != std::string::npos &&
        line.find("source: chrome://") == std::string::npos)
      found += line + "\n";
  return found;
}

TEST(ReportBrowser, SimReportRendersInChromium) {
  ASSERT_EQ(run("command -v chromium > /dev/null"), 0)
      << "chromium is not installed (./servo installs it)";
  const std::string dir =
      std::string(HDD_BINARY_DIR) + "/report_browser_" + std::to_string(::getpid());
  fs::remove_all(dir);
  ASSERT_EQ(
      run(kTools + "/hddservo_sim " + kSource + "/config/scenarios/demo.yaml --duration 6 --out " +
          dir + " > " + dir + ".sim.out 2>&1"),
      0)
      << slurp(dir + ".sim.out");
  const std::string report = dir + "/report.html";
  ASSERT_TRUE(fs::exists(report)) << "servo sim writes report.html unless --no-report";
  const std::string written_by_sim = slurp(report);
  ASSERT_EQ(run(kTools + "/hddservo_report " + dir + " > /dev/null"), 0);
  EXPECT_EQ(slurp(report), written_by_sim) << "servo report DIR gives the same page";
  EXPECT_EQ(written_by_sim.find("://"), std::string::npos) << "the page names no URL";

  const std::string url = "file://" + fs::canonical(report).string();
  ASSERT_EQ(chromium(dir, "--screenshot=" + dir + "/shot.png", "shot", url), 0)
      << slurp(dir + "/chromium_shot.err");
  ASSERT_EQ(chromium(dir, "--dump-dom", "dom", url), 0) << slurp(dir + "/chromium_dom.err");

  // Not blank: the screenshot has the window's size, many colours, and a fair share of ink.
  const Pixels shot = decode_png(dir + "/shot.png");
  ASSERT_EQ(shot.width, 1280u) << "no readable screenshot";
  ASSERT_EQ(shot.height, 5000u);
  std::set<uint32_t> colours;
  size_t ink = 0;
  for (size_t i = 0; i + 2 < shot.rgb.size(); i += 3) {
    const uint32_t c =
        (uint32_t{shot.rgb[i]} << 16) | (uint32_t{shot.rgb[i + 1]} << 8) | shot.rgb[i + 2];
    colours.insert(c);
    if (c != 0xffffffu) ++ink;
  }
  EXPECT_GT(colours.size(), 50u) << "a report has text, plots in several colours, tables";
  const double ink_share =
      static_cast<double>(ink) / (shot.width * static_cast<double>(shot.height));
  EXPECT_GT(ink_share, 0.03) << "the screenshot is nearly blank";

  // Every section rendered, with its figures.
  const std::string dom = slurp(dir + "/chromium_dom.out");
  for (const char* id : hddservo::report::kReportSections)
    EXPECT_NE(dom.find(std::string("<section id=\"") + id + "\">"), std::string::npos)
        << "section " << id << " missing";
  size_t svgs = 0;
  for (size_t at = dom.find("<svg"); at != std::string::npos; at = dom.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 4u) << "a sim has the timeline, the seek traces, the PES spectrum and the loop "
                         "(no timing histograms)";

  EXPECT_EQ(
      console_messages(dir + "/chromium_shot.err") + console_messages(dir + "/chromium_dom.err"),
      "");
  for (const char* tag : {"shot", "dom"}) {
    const std::vector<std::string> requests =
        page_requests(dir + "/netlog_" + std::string(tag) + ".json");
    EXPECT_TRUE(requests.empty()) << "the page made a network request: " << requests.front();
  }
  fs::remove_all(dir + "/chromium_profile_shot");
  fs::remove_all(dir + "/chromium_profile_dom");
}

}  // namespace

// privacy.html: the leakage table of every scheme and, for a few images, the photo with its
// words beside each scheme's output and what the attacker read.

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "obscura/eval/report.h"
#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/privacy/frontier_chart.h"
#include "obscura/privacy/privacy_report.h"
#include "obscura/util/base64.h"

namespace obscura {
namespace {

std::string format_db(double value) { return std::isfinite(value) ? fmt::format("{:.1f}", value) : "&infin;"; }

std::string words_cell(const TextLeakage& t) {
  return fmt::format("<td>{}/{} ({:.0f}%)</td><td>{:.0f}%</td>", t.exact, t.rendered, 100 * t.exact_fraction(),
                     100 * t.within_one_fraction());
}

std::string kind_cell(int exact, int rendered) {
  return rendered ? fmt::format("<td>{}/{}</td>", exact, rendered) : std::string("<td>&ndash;</td>");
}

cv::Rect scaled(const cv::Rect& box, double scale) {
  return {static_cast<int>(std::lround(box.x * scale)), static_cast<int>(std::lround(box.y * scale)),
          std::max(1, static_cast<int>(std::lround(box.width * scale))),
          std::max(1, static_cast<int>(std::lround(box.height * scale)))};
}

// An image with boxes and labels drawn over it in SVG, so the text stays sharp.
struct Overlay {
  cv::Rect box;
  std::string label;
  std::string colour;
};

std::string figure_svg(const std::string& jpeg, cv::Size size, const std::vector<Overlay>& overlays) {
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\">"
      "<image width=\"{0}\" height=\"{1}\" href=\"data:image/jpeg;base64,{2}\"/>",
      size.width, size.height, base64_encode(jpeg));
  for (const Overlay& o : overlays) {
    svg += fmt::format(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>"
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" font-family=\"sans-serif\" fill=\"{}\" stroke=\"black\" "
        "stroke-width=\"0.3\" paint-order=\"stroke\">{}</text>",
        o.box.x, o.box.y, o.box.width, o.box.height, o.colour, o.box.x, std::max(10, o.box.y - 2), o.colour,
        html_escape(o.label));
  }
  return svg + "</svg>";
}

}  // namespace

std::string PrivacyReport::to_html() const {
  const bool calibrated = settings.value("calibrated_attacker", false);
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Obscura privacy report</title><style>"
      "body { font-family: system-ui, sans-serif; margin: 2em; color: #222; }"
      "table { border-collapse: collapse; margin: 1em 0; }"
      "th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }"
      "th { background: #f3f3f3; } td:first-child { text-align: left; font-family: monospace; }"
      ".examples { display: flex; flex-wrap: wrap; gap: 12px; }"
      "figure { margin: 0; } figcaption { font-family: monospace; font-size: 12px; max-width: 480px; }"
      "</style></head><body>\n<h1>Privacy leakage per obfuscation</h1>\n";
  html += fmt::format(
      "<p>{} images. Words drawn onto each image (upright on plain ground as signs, and warped onto the photo's "
      "surfaces) are read back by {}; persons, vehicles and screens (NanoDet-m) and faces (YuNet) found in the "
      "original are looked for again in the obfuscated image; a simple attacker inverts blur (Wiener) and "
      "pixelization (bicubic). Lower is more private, except bits per pixel, which is the stored size.</p>\n",
      images.size(),
      calibrated ? "the calibrated attacker (PP-OCRv4 text lines, Tesseract per line at several scales, modes and "
                   "both polarities, on the received image and on the renderings an attacker would make of it) and "
                   "by the old one (Tesseract's sparse reading of the whole image)"
                 : "Tesseract (sparse reading of the whole image)");
  html += "<table><tr><th>method</th>";
  if (calibrated) html += "<th>words read (calibrated)</th><th>within 1 edit</th><th>signs</th><th>surfaces</th>";
  html +=
      "<th>words read (old)</th><th>within 1 edit</th>"
      "<th>persons</th><th>vehicles</th><th>screens</th><th>faces</th>"
      "<th>attack</th><th>PSNR dB</th><th>SSIM</th><th>bits / pixel</th></tr>\n";
  for (size_t s = 0; s < schemes.size(); ++s) {
    const PrivacyMeasurement m = total(s);
    html += "<tr><td>" + html_escape(names[s]) + "</td>";
    if (calibrated) {
      const TextLeakage& t = m.text_calibrated;
      html += words_cell(t) + kind_cell(t.exact - t.surface_exact, t.rendered - t.surface_rendered) +
              kind_cell(t.surface_exact, t.surface_rendered);
    }
    html += words_cell(m.text);
    for (const std::string& category : privacy_categories()) {
      const CategoryLeakage& c = m.objects.at(category);
      html += c.original ? fmt::format("<td>{}/{}</td>", c.recalled, c.original) : std::string("<td>&ndash;</td>");
    }
    html += fmt::format("<td>{}</td><td>{}</td><td>{:.3f}</td><td>{:.3f}</td></tr>\n", html_escape(m.attack),
                        format_db(m.psnr_attack), m.ssim_attack, m.bits_per_pixel);
  }
  html += "</table>\n<p>Objects: found again / found in the original (IoU &ge; " +
          fmt::format("{}", settings.value("min_iou", 0.5)) +
          "). PSNR and SSIM: the attacker's reconstruction against the input with its words.</p>\n";
  const std::vector<FrontierPoint> points = frontier();
  if (!points.empty()) {
    html += "<h2>Privacy and utility</h2>\n<p>Localization recall (from the <code>eval</code> outputs given with "
            "<code>--recall</code>) against what leaks. Up and to the left is better.</p>\n" +
            frontier_svg(points);
  }
  if (!examples.empty()) {
    html += "<h2>Examples</h2>\n<p>The image with its words (yellow), then each scheme's output as the attacker "
            "received it, with what the calibrated attacker read: <span style=\"color:#0a0\">green</span> where "
            "it is a drawn word, <span style=\"color:#d00\">red</span> otherwise.</p>\n";
  }
  for (const PrivacyExample& example : examples) {
    html += "<h3>" + html_escape(example.image) + "</h3>\n<div class=\"examples\">";
    std::vector<Overlay> truth;
    for (const RenderedWord& word : example.words) {
      truth.push_back({scaled(word.box, example.scale), word.text + (word.on_surface ? " (surface)" : ""), "#fd0"});
    }
    const cv::Mat shown = decode_image(example.worded_jpeg, {}, example.image);
    html += "<figure>" + figure_svg(example.worded_jpeg, shown.size(), truth) +
            fmt::format("<figcaption>with its {} words</figcaption></figure>", example.words.size());
    for (size_t s = 0; s < schemes.size() && s < example.received_jpeg.size(); ++s) {
      std::vector<Overlay> reads;
      for (const AttackerRead& read : example.reads[s]) {
        const bool right = reads_rendered_word(read.word, example.words);
        reads.push_back({scaled(read.word.box, example.scale), read.word.text, right ? "#0c0" : "#f22"});
      }
      const TextLeakage& t = example.leakage[s];
      html += "<figure>" + figure_svg(example.received_jpeg[s], shown.size(), reads) +
              fmt::format("<figcaption>{}: {} of {} words read</figcaption></figure>", html_escape(names[s]), t.exact,
                          t.rendered);
    }
    html += "</div>\n";
  }
  html += "<h2>Settings</h2>\n<pre>" + html_escape(settings.dump(2)) + "</pre>\n</body></html>\n";
  return html;
}

}  // namespace obscura

#include "obscura/obfuscation/obfuscator.h"

#include <set>

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

Params params_of(std::initializer_list<std::pair<const std::string, std::string>> items) {
  return Params(std::map<std::string, std::string>(items));
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ObfuscationScheme, JsonRoundTrip) {
  ObfuscationScheme scheme{"segment", params_of({{"granularity", "fine"}, {"render", "borders"}})};
  const ObfuscationScheme back = ObfuscationScheme::from_json(scheme.to_json());
  EXPECT_EQ(back, scheme);
  EXPECT_EQ(scheme.to_json()["params"]["render"], "borders");
  EXPECT_NE(error_of([] { ObfuscationScheme::from_json(nlohmann::json::parse(R"({"params": {}})")); }).find("'method'"),
            std::string::npos);
  EXPECT_NE(error_of([] { ObfuscationScheme::from_json(nlohmann::json::parse(R"({"method": "blur", "params": {"ksize": 41}})")); })
                .find("'ksize' must be a string"),
            std::string::npos);
}

TEST(ObfuscationScheme, StringRoundTripKeepsListValues) {
  const ObfuscationScheme scheme{"anonymize", params_of({{"classes", "person,car,face"}, {"color", "0,0,0"}, {"fill", "single"}})};
  EXPECT_EQ(scheme.to_string(), "anonymize(classes=person,car,face,color=0,0,0,fill=single)");
  EXPECT_EQ(ObfuscationScheme::parse(scheme.to_string()), scheme);
  EXPECT_EQ(ObfuscationScheme::parse("original"), (ObfuscationScheme{"original", Params()}));
  EXPECT_FALSE(error_of([] { ObfuscationScheme::parse("blur(ksize=41"); }).empty());
  EXPECT_FALSE(error_of([] { ObfuscationScheme::parse("blur(,ksize=41)"); }).empty());
  EXPECT_FALSE(error_of([] { ObfuscationScheme::parse("(ksize=41)"); }).empty());
}

TEST(ObfuscationRegistry, ListsEveryMethodWithPrivacyLevels) {
  std::set<std::string> names;
  for (const MethodInfo& method : list_methods()) {
    names.insert(method.name);
    EXPECT_FALSE(method.description.empty()) << method.name;
  }
  EXPECT_EQ(names, (std::set<std::string>{"original", "blur", "pixelize", "canny", "edges-ldc", "segment", "labels",
                                          "anonymize"}));
  for (const MethodInfo& method : list_methods()) {
    if (method.name == "segment" || method.name == "labels") {
      EXPECT_EQ(method.privacy, PrivacyLevel::whole_image);
    }
    if (method.name == "anonymize") {
      EXPECT_EQ(method.privacy, PrivacyLevel::partial);
      // The paper's classes no bundled detector covers are named.
      std::string notes;
      for (const std::string& note : method.notes) notes += note;
      for (const char* unsupported : {"painting", "mirror", "poster", "flag", "bulletin_board"}) {
        EXPECT_NE(notes.find(unsupported), std::string::npos) << unsupported;
      }
    }
    if (method.name == "blur" || method.name == "pixelize" || method.name == "canny") {
      EXPECT_EQ(method.privacy, PrivacyLevel::none);
    }
  }
}

TEST(ObfuscationRegistry, ListedDefaultsAreTheResolvedDefaults) {
  for (const MethodInfo& method : list_methods()) {
    if (method.name == "labels") continue;  // needs dir
    const ObfuscationScheme resolved = resolve_scheme({method.name, Params()});
    for (const ParamInfo& param : method.params) {
      if (param.name == "classes") continue;  // 'default' expands to the list
      ASSERT_TRUE(resolved.params.has(param.name)) << method.name << "." << param.name;
      EXPECT_EQ(resolved.params.values().at(param.name), param.default_value) << method.name << "." << param.name;
    }
    EXPECT_EQ(resolved.params.values().size(), method.params.size()) << method.name;
  }
}

TEST(ObfuscationRegistry, ResolveValidates) {
  EXPECT_NE(error_of([] { resolve_scheme({"sam", Params()}); }).find("unknown obfuscation method 'sam'"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"blur", params_of({{"ksize", "40"}})}); }).find("must be odd"), std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"blur", params_of({{"kszie", "41"}})}); }).find("unknown parameter(s) kszie"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"segment", params_of({{"granularity", "medium"}})}); }).find("coarse|fine"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"labels", Params()}); }).find("'dir'"), std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"anonymize", params_of({{"classes", "painting"}})}); }).find("needs label maps"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"anonymize", params_of({{"classes", "unicorn"}})}); }).find("unknown class"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_scheme({"anonymize", params_of({{"color", "255,0"}})}); }).find("R,G,B"),
            std::string::npos);
  // Resolution is idempotent and fills the same defaults for equivalent schemes.
  const ObfuscationScheme a = resolve_scheme({"blur", params_of({{"ksize", "41"}})});
  EXPECT_EQ(a.params.values().at("sigma"), "6.5");
  EXPECT_EQ(resolve_scheme(a), a);
  EXPECT_EQ(resolve_scheme({"blur", params_of({{"ksize", "81"}})}).params.values().at("sigma"), "12.5");
  EXPECT_EQ(resolve_scheme({"segment", Params()}), resolve_scheme({"segment", params_of({{"granularity", "fine"}})}));
  EXPECT_EQ(resolve_scheme({"anonymize", params_of({{"classes", "paper"}, {"labels", "/x"}})}).params.values().at("classes"),
            "animal,person,car,boat,bus,truck,airplane,van,ship,minibike,bicycle,painting,mirror,signboard,book,"
            "computer,television_receiver,poster,screen,crt_screen,monitor,bulletin_board,clock,flag");
}

TEST(ObfuscationRegistry, SameObfuscationIgnoresDefaultsAndDataLocations) {
  EXPECT_TRUE(same_obfuscation({"segment", Params()}, {"segment", params_of({{"render", "borders"}})}));
  EXPECT_FALSE(same_obfuscation({"segment", Params()}, {"segment", params_of({{"granularity", "coarse"}})}));
  EXPECT_FALSE(same_obfuscation({"blur", Params()}, {"pixelize", Params()}));
  // Query and map keep their label maps in different folders.
  EXPECT_TRUE(same_obfuscation({"labels", params_of({{"dir", "/map/labels"}})}, {"labels", params_of({{"dir", "/q"}})}));
  EXPECT_FALSE(same_obfuscation({"labels", params_of({{"dir", "/a"}})},
                                {"labels", params_of({{"dir", "/a"}, {"render", "semantic"}})}));
}

TEST(ObfuscationRegistry, ARecordedSchemeKeepsTheBehaviourOfParametersAddedSince) {
  // A segment map recorded before `input_borders` existed had its borders on the working
  // grid; one recorded since says which it used, and that is kept.
  const ObfuscationScheme now = resolve_scheme({"segment", Params()});
  ASSERT_EQ(now.params.values().at("input_borders"), "1");
  Params old_params;
  for (const auto& [key, value] : now.params.values()) {
    if (key != "input_borders") old_params.set(key, value);
  }
  EXPECT_EQ(recorded_scheme({"segment", old_params}).params.values().at("input_borders"), "0");
  EXPECT_EQ(recorded_scheme(now), now);
  EXPECT_EQ(recorded_scheme({"blur", Params()}), (ObfuscationScheme{"blur", Params()}));
  EXPECT_NE(error_of([] { recorded_scheme({"no-such-method", Params()}); }).find("no-such-method"), std::string::npos);
}

TEST(ObfuscationRegistry, MissingModelFailsAtConstruction) {
  const std::string error = error_of([] { make_obfuscator({"edges-ldc", Params()}, "/nonexistent/models"); });
  EXPECT_NE(error.find("ldc_480x640.onnx not found in /nonexistent/models"), std::string::npos) << error;
}

}  // namespace
}  // namespace obscura

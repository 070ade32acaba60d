// The SDK's prompt templates (arcmas/toolkit/prompt_template.hpp): rendering,
// sections, and the located errors a template author gets.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "arcmas/toolkit/prompt_template.hpp"

using arcmas::sdk::PromptFields;
using arcmas::sdk::PromptTemplate;
using arcmas::sdk::PromptValues;
using arcmas::sdk::TemplateError;
using Kind = PromptFields::Kind;
namespace sdk = arcmas::sdk;

namespace {

enum : std::size_t { kV,
                     kN,
                     kName,
                     kOn,
                     kUnit };

const PromptFields& fields() {
  static const PromptFields f = {
      {"v", Kind::number}, {"n", Kind::integer}, {"name", Kind::text}, {"on", Kind::flag}, {"unit", Kind::text}};
  return f;
}

PromptValues values(double v = 0.25, bool on = true, const std::string& unit = "ppm") {
  PromptValues p(fields());
  p.number(kV, v);
  p.integer(kN, 7);
  p.text(kName, "agent_1");
  p.flag(kOn, on);
  p.text(kUnit, unit);
  return p;
}

std::string render(const std::string& text, const PromptValues& p = values()) {
  return PromptTemplate(text, "t.txt", fields()).render(p);
}

/** The what() of compiling @p text, or "<no error>". */
std::string error_of(const std::string& text) {
  try {
    PromptTemplate(text, "prompts/t.txt", fields());
  } catch (const TemplateError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST_CASE("prompt template: text without placeholders is copied as it is") {
  CHECK(render("") == "");
  CHECK(render("plain text") == "plain text");
  // Single braces, and a closing pair on its own, are text: JSON needs no escaping.
  CHECK(render(R"(Reply {"mode": "IDLE" | "ACTIVE", "x": {"y": 1}}.)") ==
        R"(Reply {"mode": "IDLE" | "ACTIVE", "x": {"y": 1}}.)");
  CHECK(render("a } b { c }} d") == "a } b { c }} d");
}

TEST_CASE("prompt template: one final newline is not part of the template") {
  CHECK(render("line\n") == "line");
  CHECK(render("line\r\n") == "line");
  CHECK(render("line\n\n") == "line\n");
  CHECK(render("two\nlines") == "two\nlines");
}

TEST_CASE("prompt template: values, with and without a format") {
  // Without a format, as {fmt}'s "{}": the shortest text that reads back.
  CHECK(render("{{v}}") == "0.25");
  CHECK(render("{{v}}", values(5.0)) == "5");
  CHECK(render("{{v}}", values(1800.0)) == "1800");
  CHECK(render("{{v}}", values(100000.0)) == "100000");
  CHECK(render("{{n}} {{name}} {{on}}") == "7 agent_1 true");
  CHECK(render("{{on}}", values(0, false)) == "false");
  // With one, byte for byte as {fmt} formats it.
  CHECK(render("{{v:+.3f}}|{{v:.4f}}|{{v:.0f}}", values(0.5)) == "+0.500|0.5000|0");
  CHECK(render("{{v:+.2f}}", values(-1.25)) == "-1.25");
  CHECK(render("[{{name:>9}}] [{{n:03}}]") == "[  agent_1] [007]");
  // Blanks around the name are allowed.
  CHECK(render("{{ v }} {{ v:.1f }}") == "0.25 0.2");
  CHECK(render("{{unit}}/min and {{unit}}*s") == "ppm/min and ppm*s");
}

TEST_CASE("prompt template: sections") {
  SECTION("inline, on a flag and on a text") {
    const std::string t = "C{{#unit}} [{{unit}}]{{/unit}}; {{#on}}on{{/on}}{{^on}}off{{/on}}";
    CHECK(render(t) == "C [ppm]; on");
    CHECK(render(t, values(0, false, "")) == "C; off");
  }
  SECTION("a line holding only a section tag disappears, newline and all") {
    const std::string t =
        "before\n"
        "{{^on}}\n"
        "  (switched off)\n"
        "  {{/on}}  \n"
        "\n"
        "after\n";
    CHECK(render(t) == "before\n\nafter");
    CHECK(render(t, values(0, false)) == "before\n  (switched off)\n\nafter");
  }
  SECTION("a tag that shares its line with text keeps the line") {
    const std::string t = "a\n{{#on}}x{{/on}}\nb";
    CHECK(render(t) == "a\nx\nb");
    CHECK(render(t, values(0, false)) == "a\n\nb");
  }
  SECTION("sections nest") {
    const std::string t = "{{#on}}<{{#unit}}{{unit}}{{/unit}}{{^unit}}none{{/unit}}>{{/on}}";
    CHECK(render(t) == "<ppm>");
    CHECK(render(t, values(0, true, "")) == "<none>");
    CHECK(render(t, values(0, false)) == "");
  }
}

TEST_CASE("prompt template: an unknown placeholder is located, with the names on offer") {
  CHECK(error_of("first line\n  v = {{v:+.3f}}, w = {{w}}\n") ==
        "prompts/t.txt:2:23: unknown placeholder 'w'; expected one of n, name, on, unit, v");
  // Columns count characters, not bytes.
  CHECK_THAT(error_of("T \xC2\xB0"
                      "C: {{temp}}"),
             Catch::StartsWith("prompts/t.txt:1:7: unknown placeholder 'temp'"));
  CHECK_THAT(error_of("{{#off}}x{{/off}}"), Catch::StartsWith("prompts/t.txt:1:1: unknown placeholder 'off'"));
  try {
    PromptTemplate("\n\n   {{foo}}", "prompts/t.txt", fields());
    FAIL("no error");
  } catch (const TemplateError& e) {
    CHECK(e.file() == "prompts/t.txt");
    CHECK(e.line() == 3);
    CHECK(e.column() == 4);
    CHECK(e.message() == "unknown placeholder 'foo'; expected one of n, name, on, unit, v");
  }
}

TEST_CASE("prompt template: the other mistakes are located too") {
  CHECK_THAT(error_of("x {{v"), Catch::StartsWith("prompts/t.txt:1:3: '{{' without a closing '}}'"));
  CHECK_THAT(error_of("{{}}"), Catch::StartsWith("prompts/t.txt:1:1: malformed placeholder '{{}}'"));
  CHECK_THAT(error_of("{{v w}}"), Catch::StartsWith("prompts/t.txt:1:1: malformed placeholder '{{v w}}'"));
  CHECK_THAT(error_of("{{{v}}}"), Catch::StartsWith("prompts/t.txt:1:1: malformed placeholder"));
  CHECK_THAT(error_of("{{v:{}}}"), Catch::StartsWith("prompts/t.txt:1:1: malformed placeholder"));
  CHECK_THAT(error_of("{{v:d}}"),
             Catch::StartsWith("prompts/t.txt:1:1: format ':d' does not suit the number 'v'"));
  CHECK_THAT(error_of("{{name:+.3f}}"),
             Catch::StartsWith("prompts/t.txt:1:1: format ':+.3f' does not suit the text 'name'"));
  CHECK(error_of("{{#v}}x{{/v}}") == "prompts/t.txt:1:1: 'v' is a number; a section needs a flag or a text");
  CHECK(error_of("a\n{{#on}}x") == "prompts/t.txt:2:1: section '{{#on}}' is never closed");
  CHECK(error_of("x{{/on}}") == "prompts/t.txt:1:2: '{{/on}}' closes no section");
  CHECK(error_of("{{#on}}{{^unit}}x{{/on}}{{/unit}}") ==
        "prompts/t.txt:1:18: '{{/on}}' does not close the open section '{{^unit}}' (line 1, column 8)");
  CHECK(error_of("{{#on:x}}y{{/on}}").find("malformed placeholder") != std::string::npos);
}

TEST_CASE("prompt template: what a template uses, unset values and the values as data") {
  const PromptTemplate t("{{v}} {{#on}}x{{/on}}", "t.txt", fields());
  CHECK(t.uses(kV));
  CHECK(t.uses(kOn));
  CHECK_FALSE(t.uses(kName));
  CHECK(t.file() == "t.txt");

  PromptValues partial(fields());
  partial.number(kV, 1.5);
  CHECK(t.render(partial) == "1.5 ");  // an unset flag is false
  CHECK(PromptTemplate("[{{name}}]", "t.txt", fields()).render(partial) == "[]");
  CHECK(partial.to_json() ==
        nlohmann::json{{"v", 1.5}, {"n", nullptr}, {"name", nullptr}, {"on", nullptr}, {"unit", nullptr}});
  CHECK(values().to_json() ==
        nlohmann::json{{"v", 0.25}, {"n", 7}, {"name", "agent_1"}, {"on", true}, {"unit", "ppm"}});

  // Rendering twice with other values reuses the compiled form.
  const PromptTemplate u("{{v:.1f}}{{^on}}!{{/on}}", "t.txt", fields());
  CHECK(u.render(values(1.0)) == "1.0");
  CHECK(u.render(values(2.0, false)) == "2.0!");
}

TEST_CASE("prompt template: a plugin's own mistakes are logic errors") {
  PromptFields f;
  CHECK(f.add("a", Kind::number) == 0);
  CHECK(f.add("b_2", Kind::flag) == 1);
  CHECK_THROWS_AS(f.add("a", Kind::text), std::logic_error);
  CHECK_THROWS_AS(f.add("2b", Kind::text), std::logic_error);
  CHECK_THROWS_AS(f.add("a-b", Kind::text), std::logic_error);
  PromptValues p(f);
  CHECK_THROWS_AS(p.text(0, "x"), std::logic_error);  // "a" is a number
  PromptFields other = {{"x", Kind::number}};
  CHECK_THROWS_AS(PromptTemplate("{{a}}", "t.txt", f).render(PromptValues(other)), std::logic_error);
}

TEST_CASE("prompt template: a plugin compiles the template its params name, from the create() context") {
  const sdk::Context context(nlohmann::json{
      {"name", "agent_1"},
      {"prompts",
       {{"good", {{"file", "dir/good.txt"}, {"text", "v = {{v:.2f}}\n"}}},
        {"bad", {{"file", "dir/bad.txt"}, {"text", "ok\n  {{nope}}"}}}}}});
  auto key_and_message = [&](const nlohmann::json& params) -> std::pair<std::string, std::string> {
    try {
      sdk::prompt_template(sdk::Params(params, "agents.0.params.prompts"), "state", context, fields());
    } catch (const sdk::ParamError& e) {
      return {e.key(), e.what()};
    }
    return {"<no error>", ""};
  };
  const auto t = sdk::prompt_template(sdk::Params(nlohmann::json{{"state", "good"}}), "state", context, fields());
  CHECK(t.render(values()) == "v = 0.25");
  CHECK(t.file() == "dir/good.txt");

  auto [key, message] = key_and_message({{"state", "bad"}});
  CHECK(key == "agents.0.params.prompts.state");
  CHECK_THAT(message, Catch::StartsWith("dir/bad.txt:2:3: unknown placeholder 'nope'"));
  std::tie(key, message) = key_and_message({{"state", "missing"}});
  CHECK(key == "agents.0.params.prompts.state");
  CHECK(message == "no prompt template named 'missing'; the architecture's prompts declare bad, good");
  std::tie(key, message) = key_and_message(nlohmann::json::object());
  CHECK(key == "agents.0.params.prompts.state");
  CHECK(sdk::prompt_names(sdk::Context(nlohmann::json::object())).empty());
  CHECK_FALSE(sdk::prompt_source(sdk::Context(nlohmann::json::object()), "good"));
}

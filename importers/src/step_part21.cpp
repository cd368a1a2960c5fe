#include "step_part21.h"

#include <fmt/format.h>
#include <strings.h>

#include <Interface_Check.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <StepData_FileRecognizer.hxx>
#include <StepData_StepReaderData.hxx>
#include <StepData_StepReaderTool.hxx>
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string_view>

#include "step_reference_check.h"

namespace cad2sg::detail {

namespace {

// What StepFile_ReadData names records it makes itself.
constexpr const char* kSubListType = "/* (SUB) */";  // an untyped sub-list
constexpr const char* kComplexPart = "#0";  // a header entity, or a complex part after the first

/// Thrown inside the parser when the text leaves the subset it reproduces.
struct Decline {
    size_t at;
    std::string what;
    bool refuse = false;  ///< OpenCASCADE's parser cannot take it either
};

constexpr const char* kScopeRefusal =
    "a STEP scope (&SCOPE ... ENDSCOPE), which OpenCASCADE 7.6's STEP parser cannot read (it "
    "aborts the process)";

/// Offset of the first "&SCOPE" (any case) in `text`, or npos.
size_t find_scope(const std::string& text) {
    for (size_t p = text.find('&'); p != std::string::npos; p = text.find('&', p + 1))
        if (strncasecmp(text.c_str() + p + 1, "SCOPE", 5) == 0) return p;  // stops at the NUL
    return std::string::npos;
}

enum class Tok : uint8_t {
    eof,
    step,     // ISO-10303-21;
    header,   // HEADER;
    endsec,   // ENDSEC;
    data,     // DATA;
    end_iso,  // END-ISO-10303-21; (the scanner then skips the rest of the file)
    entity,   // #12 before '='
    ident,    // #12 as a parameter
    quid,     // a parameter value: number, string, enumeration, hexadecimal, $, *
    type,     // an entity or parameter type name
    lparen,
    rparen,
    comma,
    equal,
    semicolon,
};

struct Token {
    Tok kind = Tok::eof;
    Interface_ParamType param = Interface_ParamMisc;  // for quid
    const char* text = nullptr;                       // for entity, ident, quid, type
};

inline bool is_digit(unsigned char c) { return c >= '0' && c <= '9'; }
inline bool is_upper(unsigned char c) { return c >= 'A' && c <= 'Z'; }
inline bool is_word(unsigned char c) {  // [a-zA-Z0-9_]
    return is_digit(c) || is_upper(c) || (c >= 'a' && c <= 'z') || c == '_';
}
inline bool is_enum_char(unsigned char c) { return is_digit(c) || is_upper(c) || c == '_'; }
inline bool is_hex(unsigned char c) { return is_digit(c) || (c >= 'A' && c <= 'F'); }

/// The flex scanner of OpenCASCADE 7.6 (StepFile/step.lex), rule by rule: at each position
/// the longest match wins, the earlier rule on a tie. Tokens outside the subset decline.
/// `s` is NUL-terminated and holds no other NUL.
class Scanner {
  public:
    Scanner(const char* s, size_t n, char* arena) : s_(s), n_(n), out_(arena) {}

    Token next() {
        for (;;) {
            if (p_ >= n_ || end_) return {};
            const auto c = static_cast<unsigned char>(s_[p_]);
            switch (c) {
                case ' ':
                case '\t':
                case '\r':
                case '\n':
                    ++p_;
                    continue;
                case '/':
                    if (s_[p_ + 1] == '*') {
                        skip_comment();
                        continue;
                    }
                    decline("'/' (a scope's export list)");
                case '\'':
                    return text();
                case '#':
                    return number_sign();
                case '(':
                    ++p_;
                    return {Tok::lparen};
                case ')':
                    ++p_;
                    return {Tok::rparen};
                case ',':
                    ++p_;
                    return {Tok::comma};
                case '=':
                    ++p_;
                    return {Tok::equal};
                case ';':
                    ++p_;
                    return {Tok::semicolon};
                case '$':
                    return quid(1, Interface_ParamVoid);
                case '*':
                    return quid(1, Interface_ParamMisc);  // a derived attribute
                case '"':
                    return hexa();
                case '!':
                    return user_type();
                case '&':
                    if (keyword(p_ + 1, "SCOPE") > 0) refuse_scope();
                    decline("a '&' outside a string");
                default:
                    break;
            }
            if (is_digit(c) || c == '+' || c == '-' || c == '.') return number();
            if (is_word(c)) return word();
            decline(fmt::format("unexpected character (code {})", static_cast<int>(c)));
        }
    }

    [[noreturn]] void decline(std::string what) const { throw Decline{p_, std::move(what)}; }

    /// Gives back the arena from `text` (a token text this scanner kept) on: the texts of
    /// a dropped record.
    void rewind_arena(const char* text) { out_ = const_cast<char*>(text); }

  private:
    [[noreturn]] void refuse_scope() const { throw Decline{p_, kScopeRefusal, true}; }

    const char* keep(size_t from, size_t len) {
        char* t = out_;
        std::memcpy(t, s_ + from, len);
        t[len] = '\0';
        out_ += len + 1;
        return t;
    }

    Token quid(size_t len, Interface_ParamType type) {
        Token t{Tok::quid, type, keep(p_, len)};
        p_ += len;
        return t;
    }

    // "/*" up to the first "*/" (the Com start condition's three rules amount to that).
    void skip_comment() {
        const char* e = static_cast<const char*>(memmem(s_ + p_ + 2, n_ - p_ - 2, "*/", 2));
        if (!e) decline("unterminated comment");
        p_ = static_cast<size_t>(e - s_) + 2;
    }

    // A string runs from ' to the first ' followed by [" \n\r]* and ) or , (the Text
    // condition's end rule); its text keeps both quotes, doubled quotes and line breaks.
    Token text() {
        size_t q = p_ + 1;
        for (;;) {
            const void* hit = std::memchr(s_ + q, '\'', n_ - q);
            if (!hit) decline("unterminated string");
            const auto close = static_cast<size_t>(static_cast<const char*>(hit) - s_);
            size_t k = close + 1;
            while (s_[k] == '"' || s_[k] == ' ' || s_[k] == '\n' || s_[k] == '\r') ++k;
            if (s_[k] == ')' || s_[k] == ',') {
                Token t{Tok::quid, Interface_ParamText, keep(p_, close + 1 - p_)};
                p_ = close + 1;
                return t;
            }
            q = close + 1;
        }
    }

    // #[0-9]+ is an entity name before '=' (spaces and tabs between allowed), else a reference.
    Token number_sign() {
        size_t d = p_ + 1;
        while (is_digit(s_[d])) ++d;
        if (d == p_ + 1) decline("'#' without a number");
        size_t k = d;
        while (s_[k] == ' ' || s_[k] == '\t') ++k;
        Token t{s_[k] == '=' ? Tok::entity : Tok::ident, Interface_ParamIdent, keep(p_, d - p_)};
        p_ = d;
        return t;
    }

    // Rules starting with a digit, a sign or a dot, in the scanner's order: integer
    // [-+0-9][0-9]*, real [-+.0-9][.0-9]+, real with exponent ...E[-+0-9][0-9]*,
    // enumeration [.]*[A-Z0-9_]+[.], type [a-zA-Z0-9_]+.
    Token number() {
        const size_t p = p_;
        const auto c = static_cast<unsigned char>(s_[p]);
        size_t integer = 0, real = 0, real_exp = 0, enumeration = 0, type = 0;
        size_t k;
        if (c != '.') {
            for (k = p + 1; is_digit(s_[k]);) ++k;
            integer = k - p;
        }
        for (k = p + 1; is_digit(s_[k]) || s_[k] == '.';) ++k;
        if (k > p + 1) real = k - p;
        if (real > 0 && s_[p + real] == 'E') {
            const auto e = static_cast<unsigned char>(s_[p + real + 1]);
            if (is_digit(e) || e == '+' || e == '-') {
                for (k = p + real + 2; is_digit(s_[k]);) ++k;
                real_exp = k - p;
            }
        }
        enumeration = enum_length(p);
        if (is_digit(c)) {
            for (k = p; is_word(s_[k]);) ++k;
            type = k - p;
        }
        const size_t best = std::max({integer, real, real_exp, enumeration, type});
        if (best == 0) decline("a lone '.'");
        if (best == integer) {
            if (integer == 1 && !is_digit(c)) decline("a sign without digits");
            return quid(integer, Interface_ParamInteger);
        }
        if (best == real || best == real_exp) return quid(best, Interface_ParamReal);
        if (best == enumeration) return quid(best, Interface_ParamEnum);
        decline("a name starting with a digit");
    }

    size_t enum_length(size_t p) const {
        size_t k = p;
        while (s_[k] == '.') ++k;
        const size_t run = k;
        while (is_enum_char(s_[k])) ++k;
        return (k > run && s_[k] == '.') ? k + 1 - p : 0;
    }

    /// Length of `kw` (upper case) at p, case-insensitively; 0 if it is not there.
    size_t keyword(size_t p, std::string_view kw) const {
        for (size_t i = 0; i < kw.size(); ++i) {
            auto c = static_cast<unsigned char>(s_[p + i]);
            if (c >= 'a' && c <= 'z') c = static_cast<unsigned char>(c - 'a' + 'A');
            if (c != static_cast<unsigned char>(kw[i])) return 0;
        }
        return kw.size();
    }

    /// (?i:PREFIX)[0-9\-]*; at p.
    size_t numbered_keyword(size_t p, std::string_view prefix) const {
        if (keyword(p, prefix) == 0) return 0;
        size_t k = p + prefix.size();
        while (is_digit(s_[k]) || s_[k] == '-') ++k;
        return s_[k] == ';' ? k + 1 - p : 0;
    }

    // Rules starting with a letter or '_', in the scanner's order: enumeration, the section
    // keywords, ENDSCOPE, type.
    Token word() {
        const size_t p = p_;
        size_t k = p;
        while (is_word(s_[k])) ++k;
        const size_t type = k - p;
        const size_t enumeration = enum_length(p);
        const size_t step = keyword(p, "STEP;"), header = keyword(p, "HEADER;"),
                     endsec = keyword(p, "ENDSEC;"), data = keyword(p, "DATA;"),
                     endstep = keyword(p, "ENDSTEP;"), end_iso = numbered_keyword(p, "END-ISO"),
                     iso = numbered_keyword(p, "ISO"), endscope = keyword(p, "ENDSCOPE");
        const size_t best = std::max(
            {type, enumeration, step, header, endsec, data, endstep, end_iso, iso, endscope});
        auto take = [&](Tok kind) {
            p_ += best;
            return Token{kind};
        };
        if (best == enumeration) return quid(best, Interface_ParamEnum);
        if (best == step) return take(Tok::step);
        if (best == header) return take(Tok::header);
        if (best == endsec) return take(Tok::endsec);
        if (best == data) return take(Tok::data);
        if (best == endstep) decline("ENDSTEP; instead of END-ISO-10303-21;");
        if (best == end_iso) {
            end_ = true;  // the End start condition: everything after is skipped
            return take(Tok::end_iso);
        }
        if (best == iso) return take(Tok::step);
        if (best == endscope) refuse_scope();
        Token t{Tok::type, Interface_ParamMisc, keep(p, type)};
        p_ += type;
        return t;
    }

    Token hexa() {
        size_t k = p_ + 1;
        while (is_hex(s_[k])) ++k;
        if (k == p_ + 1 || s_[k] != '"') decline("a '\"' that starts no hexadecimal value");
        return quid(k + 1 - p_, Interface_ParamHexa);
    }

    Token user_type() {
        size_t k = p_ + 1;
        while (is_word(s_[k])) ++k;
        if (k == p_ + 1) decline("a '!' that starts no user-defined type");
        Token t{Tok::type, Interface_ParamMisc, keep(p_, k - p_)};
        p_ = k;
        return t;
    }

    const char* s_;
    size_t n_;
    size_t p_ = 0;
    char* out_;
    bool end_ = false;
};

/// StepFile_ReadData's bookkeeping, driven by the grammar's actions (StepFile/step.yacc):
/// records in construction form a stack (an entity, then each open sub-list); a record is
/// appended when its list closes, so sub-lists come before the record that holds them.
class RecordBuilder {
  public:
    explicit RecordBuilder(Part21Records& out) : out_(out) {}

    /// Drop the simple CARTESIAN_POINT and DIRECTION records whose entity number is not in
    /// `referenced` (a bitmap; see referenced_entities), giving their arena space back to
    /// `scan`: nothing can reach them, and in bulk they are most of a file's memory.
    void drop_unreferenced(const std::vector<uint64_t>* referenced, Scanner* scan) {
        referenced_ = referenced;
        scan_ = scan;
    }

    void record_ident(const char* ident) {
        push(ident, nullptr);
        ya_rec_ = true;
        if (referenced_) {
            mark_ = {out_.records.size(), out_.params.size(), ident};
            droppable_ = false;
        }
    }
    void record_type(const char* type) {
        if (!ya_rec_) {
            push(kComplexPart, nullptr);
            droppable_ = false;
        } else if (referenced_ && (std::strcmp(type, "CARTESIAN_POINT") == 0 ||
                                   std::strcmp(type, "DIRECTION") == 0)) {
            const uint64_t id = std::strtoull(stack_[depth_ - 1].ident + 1, nullptr, 10);
            const size_t word = static_cast<size_t>(id >> 6);
            droppable_ = word >= referenced_->size() || !(((*referenced_)[word] >> (id & 63)) & 1);
        }
        stack_[depth_ - 1].type = type;
        ya_rec_ = false;
        num_sub_ = 0;
    }
    void record_type_text(const char* type) { curr_type_ = type; }
    void list_start() {
        if (num_sub_ > 0) {
            push(sub_name(num_sub_), curr_type_);
            curr_type_ = kSubListType;
        }
        ++num_sub_;
    }
    void new_arg(Interface_ParamType type, const char* text) {
        stack_[depth_ - 1].args.push_back({text, type});
    }
    /// The last closed list as a parameter of the one it is in.
    void new_sub_arg() { new_arg(Interface_ParamSub, sub_arg_); }
    void new_entity() {
        Open& top = stack_[--depth_];
        Part21Records::Record r;
        r.ident = top.ident;
        r.type = top.type;
        r.first = static_cast<uint32_t>(out_.params.size());
        r.count = static_cast<uint32_t>(top.args.size());
        out_.params.insert(out_.params.end(), top.args.begin(), top.args.end());
        out_.records.push_back(r);
        sub_arg_ = top.ident;
        if (depth_ == 0 && droppable_) {  // the whole entity, sub-lists included
            out_.records.resize(mark_.records);
            out_.params.resize(mark_.params);
            scan_->rewind_arena(mark_.ident);
            ++out_.dropped_unreferenced;
            droppable_ = false;
        }
    }
    void final_of_head() { out_.header_records = static_cast<int>(out_.records.size()); }

  private:
    struct Open {
        const char* ident = nullptr;
        const char* type = nullptr;
        std::vector<Part21Records::Param> args;
    };

    void push(const char* ident, const char* type) {
        if (depth_ == stack_.size()) stack_.emplace_back();
        Open& o = stack_[depth_++];
        o.ident = ident;
        o.type = type;
        o.args.clear();
    }

    const char* sub_name(int n) {
        if (static_cast<size_t>(n) >= sub_names_.size()) sub_names_.resize(n + 1, nullptr);
        if (!sub_names_[n]) {
            const std::string name = fmt::format("${}", n);
            auto buf = std::make_unique<char[]>(name.size() + 1);
            std::memcpy(buf.get(), name.c_str(), name.size() + 1);
            sub_names_[n] = buf.get();
            out_.texts.push_back(std::move(buf));
        }
        return sub_names_[n];
    }

    Part21Records& out_;
    std::vector<Open> stack_;
    size_t depth_ = 0;
    bool ya_rec_ = false;
    int num_sub_ = 0;
    const char* curr_type_ = kSubListType;
    const char* sub_arg_ = nullptr;
    std::vector<const char*> sub_names_;
    const std::vector<uint64_t>* referenced_ = nullptr;
    Scanner* scan_ = nullptr;
    struct Mark {
        size_t records = 0, params = 0;
        const char* ident = nullptr;
    } mark_;
    bool droppable_ = false;  ///< the entity being built is to be dropped when complete
};

/// Bitmap of the entity numbers `text` refers to ("#12" not followed by '='), counting
/// those in strings and comments too (a superset is safe); empty when the numbers are too
/// sparse for a bitmap (over 64 per byte of text).
std::vector<uint64_t> referenced_entities(const std::string& text) {
    std::vector<uint64_t> bits;
    const char* s = text.c_str();
    const size_t n = text.size();
    for (const char* p = static_cast<const char*>(std::memchr(s, '#', n)); p;
         p = static_cast<const char*>(
             std::memchr(p + 1, '#', n - static_cast<size_t>(p + 1 - s)))) {
        const char* d = p + 1;
        uint64_t id = 0;
        while (is_digit(static_cast<unsigned char>(*d)) && id < (uint64_t(1) << 58))
            id = id * 10 + static_cast<uint64_t>(*d++ - '0');
        if (d == p + 1) continue;
        const char* k = d;
        while (*k == ' ' || *k == '\t') ++k;
        if (*k == '=') continue;  // a definition
        const size_t word = static_cast<size_t>(id >> 6);
        if (word >= bits.size()) {
            if (word > n / 8 + 1024) return {};
            bits.resize(std::max(word + 1, bits.size() * 2), 0);
        }
        bits[word] |= uint64_t(1) << (id & 63);
    }
    if (bits.empty()) bits.push_back(0);
    return bits;
}

/// The grammar of StepFile/step.yacc without its error rules and scopes:
///   file   : STEP HEADER (TYPE list ';')* ENDSEC DATA bloc+ ENDSEC END-ISO
///   bloc   : ENTITY '=' (TYPE list | '(' (TYPE list)+ ')') ';'
///   list   : '(' [param (',' param)*] ')'
///   param  : IDENT | value | list | TYPE list
/// Each action runs where bison runs it (every reduction here is a default one, taken
/// before the next token is read).
class Parser {
  public:
    Parser(Scanner& scan, RecordBuilder& build) : scan_(scan), b_(build) {}

    void file() {
        expect(Tok::step, "no ISO-10303-21; at the start");
        expect(Tok::header, "no HEADER; after ISO-10303-21;");
        Token t = scan_.next();
        while (t.kind == Tok::type) {
            b_.record_type(t.text);
            list();
            expect(Tok::semicolon, "a header entity without ';'");
            t = scan_.next();
        }
        if (t.kind != Tok::endsec) scan_.decline("the header does not end with ENDSEC;");
        expect(Tok::data, "no DATA; after the header");
        b_.final_of_head();
        t = scan_.next();
        if (t.kind != Tok::entity) scan_.decline("an empty or unreadable DATA section");
        while (t.kind == Tok::entity) {
            b_.record_ident(t.text);
            expect(Tok::equal, "an entity name without '='");
            t = scan_.next();
            if (t.kind == Tok::type) {
                b_.record_type(t.text);
                list();
            } else if (t.kind == Tok::lparen) {  // a complex entity: its parts in a row
                t = scan_.next();
                if (t.kind != Tok::type) scan_.decline("a complex entity without a type");
                while (t.kind == Tok::type) {
                    b_.record_type(t.text);
                    list();
                    t = scan_.next();
                }
                if (t.kind != Tok::rparen) scan_.decline("a complex entity not closed by ')'");
            } else {
                scan_.decline("an entity without a type");
            }
            expect(Tok::semicolon, "an entity without ';'");
            t = scan_.next();
        }
        if (t.kind != Tok::endsec) scan_.decline("the DATA section does not end with ENDSEC;");
        expect(Tok::end_iso, "no END-ISO-10303-21; after the DATA section");
        // After END-ISO the scanner skips everything, as OpenCASCADE's does.
    }

  private:
    void expect(Tok kind, const char* what) {
        if (scan_.next().kind != kind) scan_.decline(what);
    }

    /// A parameter list and everything nested in it, with an explicit depth (no recursion).
    void list() {
        expect(Tok::lparen, "a type without a parameter list");
        b_.list_start();
        size_t depth = 1;
        bool after_open = true;  // just after '(': a parameter or ')' may follow
        for (;;) {
            Token t = scan_.next();
            if (t.kind == Tok::rparen) {
                b_.new_entity();
                if (--depth == 0) return;
                b_.new_sub_arg();
                after_open = false;
                continue;
            }
            if (!after_open) {
                if (t.kind != Tok::comma) scan_.decline("parameters not separated by ','");
                t = scan_.next();
            }
            switch (t.kind) {
                case Tok::ident:
                    b_.new_arg(Interface_ParamIdent, t.text);
                    break;
                case Tok::quid:
                    b_.new_arg(t.param, t.text);
                    break;
                case Tok::type:
                    b_.record_type_text(t.text);
                    if (scan_.next().kind != Tok::lparen)
                        scan_.decline("a typed parameter without '('");
                    [[fallthrough]];
                case Tok::lparen:
                    b_.list_start();
                    ++depth;
                    after_open = true;
                    continue;
                default:
                    scan_.decline("a missing or unreadable parameter");
            }
            after_open = false;
        }
    }

    Scanner& scan_;
    RecordBuilder& b_;
};

size_t line_of(const std::string& text, size_t at) {
    at = std::min(at, text.size());
    return 1 + static_cast<size_t>(
                   std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

}  // namespace

std::optional<Part21Records> parse_part21(const std::string& text, std::string& why, bool* refused,
                                          bool drop_unreferenced) {
    why.clear();
    if (refused) *refused = false;
    if (text.find('\0') != std::string::npos) {
        why = "NUL bytes in the file";
        return std::nullopt;
    }
    // The scanner reads up to the terminating NUL past a token's end. Token texts go to one
    // arena: each is a distinct piece of the file plus its NUL.
    Part21Records out;
    // Not zeroed: the pages past what the tokens use are never touched.
    std::unique_ptr<char[]> arena(new char[2 * text.size() + 16]);
    Scanner scan(text.c_str(), text.size(), arena.get());
    out.texts.push_back(std::move(arena));
    RecordBuilder build(out);
    std::vector<uint64_t> referenced;
    if (drop_unreferenced) {
        referenced = referenced_entities(text);
        if (!referenced.empty()) build.drop_unreferenced(&referenced, &scan);
    }
    Parser parser(scan, build);
    try {
        parser.file();
    } catch (const Decline& d) {
        why = fmt::format("line {}: {}", line_of(text, d.at), d.what);
        if (refused) *refused = d.refuse;
        return std::nullopt;
    }
    return out;
}

void load_part21(const Part21Records& records, const Handle(StepData_StepModel) & model,
                 const Handle(StepData_Protocol) & protocol) {
    const auto nrec = static_cast<Standard_Integer>(records.records.size());
    Handle(StepData_StepReaderData) data = new StepData_StepReaderData(
        records.header_records, nrec, static_cast<Standard_Integer>(records.params.size()),
        model->SourceCodePage());
    for (Standard_Integer num = 1; num <= nrec; ++num) {
        const Part21Records::Record& r = records.records[static_cast<size_t>(num - 1)];
        data->SetRecord(num, r.ident, r.type, r.count > 0 ? 1 : 0);
        for (uint32_t i = 0; i < r.count; ++i) {
            const Part21Records::Param& p = records.params[r.first + i];
            data->AddStepParam(num, p.text, p.type);
        }
        data->InitParams(num);
    }
    StepData_StepReaderTool tool(data, protocol);
    tool.SetErrorHandle(Standard_True);
    const Handle(StepData_FileRecognizer) no_recognizer;
    tool.PrepareHeader(no_recognizer);
    tool.Prepare(no_recognizer);
    tool.LoadModel(model);
    if (model->Protocol().IsNull()) model->SetProtocol(protocol);
    tool.Clear();
}

Part21Library::Part21Library(bool own_parser, const std::string* text, bool drop_unreferenced)
    : own_parser_(own_parser), text_(text), drop_unreferenced_(drop_unreferenced) {
    SetDumpLabel(1);  // as STEPControl_Controller sets its own
}

Standard_Integer Part21Library::ReadFile(const Standard_CString name,
                                         Handle(Interface_InterfaceModel) & model,
                                         const Handle(Interface_Protocol) & protocol) const {
    fallback_.clear();
    refusal_.clear();
    dropped_ = 0;
    const Handle(StepData_Protocol) step_protocol = Handle(StepData_Protocol)::DownCast(protocol);
    if (step_protocol.IsNull()) return 1;
    std::string own_text;
    if (!text_) {
        std::ifstream in(name, std::ios::binary | std::ios::ate);
        if (!in) return -1;  // as StepFile_Read: the file could not be opened
        own_text.resize(static_cast<size_t>(in.tellg()));
        in.seekg(0);
        if (!in.read(own_text.data(), static_cast<std::streamsize>(own_text.size()))) return -1;
    }
    const std::string& text = text_ ? *text_ : own_text;
    auto refuse = [&](std::string why) {
        refusal_ = std::move(why);
        Message::SendFail() << name << ": " << refusal_;
        return 1;
    };
    // Both parsers and OpenCASCADE's loading of sub-lists recurse per parenthesis level.
    const Part21Nesting nest = part21_nesting(text, kMaxPart21Nesting);
    if (nest.depth > kMaxPart21Nesting)
        return refuse(
            fmt::format("line {}: parameters nested more than {} parentheses deep (the "
                        "limit of this reader)",
                        nest.line, kMaxParameterNesting));
    if (nest.huge_id_line > 0)
        return refuse(
            fmt::format("line {}: entity instance number {} is above {} (the limit of "
                        "OpenCASCADE's reader)",
                        nest.huge_id_line, nest.huge_id, kMaxInstanceNumber));
    if (!own_parser_) {
        if (const size_t at = find_scope(text); at != std::string::npos)
            return refuse(fmt::format("line {}: {}", line_of(text, at), kScopeRefusal));
        fallback_ = "OpenCASCADE's parser chosen";
        return StepSelect_WorkLibrary::ReadFile(name, model, protocol);
    }
    std::string why;
    bool refused = false;
    std::optional<Part21Records> records = parse_part21(text, why, &refused, drop_unreferenced_);
    if (refused) return refuse(why);
    if (!records) {
        fallback_ = why;
        return StepSelect_WorkLibrary::ReadFile(name, model, protocol);
    }
    std::string().swap(own_text);  // the records hold their own copies
    dropped_ = records->dropped_unreferenced;
    Handle(StepData_StepModel) step_model = new StepData_StepModel;
    model = step_model;
    load_part21(*records, step_model, step_protocol);
    return 0;
}

}  // namespace cad2sg::detail

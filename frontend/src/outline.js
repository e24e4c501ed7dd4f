// The outline: the script's definitions, nested; clicking one puts the editor on its `def` (on the
// `include` that brought it in, for a definition of an included file: `select` gets the entry, whose
// `file`, `fileFrom` and `fileTo` say where it stands there).
export function showOutline(list, items, select) {
  list.replaceChildren();
  const add = (parent, entry) => {
    const li = document.createElement("li");
    const a = document.createElement("button");
    a.type = "button";
    a.className = "def";
    a.textContent = entry.params.length ? `${entry.name}(${entry.params.join(", ")})` : entry.name;
    a.addEventListener("click", () => select(entry.from, entry.to, entry));
    li.append(a);
    if (entry.file) {
      a.classList.add("included");
      a.title = `from ${entry.file}`;
    }
    if (entry.children.length) {
      const ul = document.createElement("ul");
      for (const c of entry.children) add(ul, c);
      li.append(ul);
    }
    parent.append(li);
  };
  for (const e of items) add(list, e);
  if (!items.length) {
    const li = document.createElement("li");
    li.className = "empty";
    li.textContent = "no definitions";
    list.append(li);
  }
}

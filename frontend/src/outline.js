// The outline: the script's definitions, nested; clicking one puts the editor on its `def`.
export function showOutline(list, items, select) {
  list.replaceChildren();
  const add = (parent, entry) => {
    const li = document.createElement("li");
    const a = document.createElement("button");
    a.type = "button";
    a.className = "def";
    a.textContent = entry.params.length ? `${entry.name}(${entry.params.join(", ")})` : entry.name;
    a.addEventListener("click", () => select(entry.from, entry.to));
    li.append(a);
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

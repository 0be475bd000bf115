// Small DOM helpers shared by the app's modules.

// An <li> of class `cls` with `text`.
export function listItem(text, cls) {
  const e = document.createElement('li');
  e.className = cls;
  e.textContent = text;
  return e;
}

// Offers `blob` as a download named `name`.
export function downloadBlob(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
